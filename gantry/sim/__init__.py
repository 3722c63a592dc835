"""The simulator core: the cell's configuration and files, the discrete-event
simulator, its Gymnasium environment, the baseline policies, the bounds and optimum,
and the one evaluation path. It imports no reinforcement-learning or reward-machine
code (tests/test_layering.py)."""
