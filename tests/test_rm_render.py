import shutil
from pathlib import Path

import pytest

from rewardmachines import builtin, parse
from rewardmachines.render import render, to_graphviz

needs_dot = pytest.mark.skipif(
    shutil.which("dot") is None, reason="Graphviz's dot is not installed"
)


def test_diagram_conventions() -> None:
    machine = builtin("running-example")
    source = to_graphviz(machine).source
    lines = source.splitlines()
    error_node = next(line for line in lines if "label=Error" in line)
    assert "doublecircle" in error_node
    dashed = [line for line in lines if "style=dashed" in line]
    assert len(dashed) == len(machine.forwarding_transitions())
    assert all("/ 0" in line for line in dashed)
    # Simplified labels (non-negated propositions only), as in the thesis.
    assert 'label="empty ∧ finished / 5"' in source
    assert "__start__ ->" in source
    assert "ℱ1 = {Loader empty, Loader filled (unprocessed), Loader filled (processed)}" in source


def test_full_labels() -> None:
    source = to_graphviz(builtin("running-example"), full_labels=True).source
    assert "empty ∧ finished ∧ ¬error / 5" in source


@needs_dot
@pytest.mark.parametrize("suffix", [".svg", ".png", ".pdf"])
def test_render_formats(tmp_path: Path, suffix: str) -> None:
    path = render(builtin("gantry"), tmp_path / f"gantry{suffix}")
    assert path.stat().st_size > 1000


@needs_dot
def test_jupyter_svg() -> None:
    svg = builtin("running-example")._repr_svg_()
    assert svg is not None and svg.lstrip().startswith("<?xml")


def test_a_backslash_in_a_name_is_drawn_as_itself() -> None:
    name = '"back\\\\N"'
    machine = parse(f"propositions p\nstates {name}\ninitial {name}\n{name} -> {name} : p / 0\n")
    assert machine.states == ("back\\N",)
    source = machine.to_graphviz().source
    assert 'label="back\\\\N"' in source
