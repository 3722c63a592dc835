"""The bridge to reward machines: the machine generated for a cell, the labelling
function, and the counterfactual replays of the cell."""
