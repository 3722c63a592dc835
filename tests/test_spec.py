"""The run specification: one declaration of a run's options for the parser, sweep files
and training, and sweeps that train through it rather than through argv."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from gantry.experiments import sweep
from gantry.experiments.options import train_parser
from gantry.experiments.spec import BUDGETS, RUN_FIELDS, RunSpec, choices, flag, kinds


def test_the_parser_sweeps_and_resume_read_one_declaration() -> None:
    parser = train_parser()
    options = {o for action in parser._actions for o in action.option_strings}
    for f in dataclasses.fields(RunSpec):
        assert flag(f.name) in options
    assert kinds() == sweep.OPTIONS and set(sweep.OPTIONS) == {
        f.name for f in dataclasses.fields(RunSpec) if f.name != "dqn"
    }
    assert choices() == sweep.CHOICES
    assert set(RUN_FIELDS) | set(BUDGETS) == {f.name for f in dataclasses.fields(RunSpec)}
    args = parser.parse_args(["--approach", "basic", "--episodes", "3", "--out", "x"])
    spec = RunSpec.from_args(args, {"learning_rate": 0.001})
    assert spec == RunSpec(approach="basic", episodes=3, dqn={"learning_rate": 0.001})
    assert spec.budget == RunSpec(episodes=3)


def _records(out: Path) -> list[dict[str, object]]:
    records = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    for r in records:
        r.pop("wall_seconds")
    return records


@pytest.mark.slow
def test_a_sweep_point_trains_through_the_spec_and_as_the_command_line_would(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from gantry.experiments import training

    values = {"approach": "adjusted", "preset": "fast", "episodes": 2, "seed": 3}
    assert training.train_main(["--preset", "fast", "--episodes", "2", "--seed", "3",
                                "--out", str(tmp_path / "cli")]) == 0  # fmt: skip

    def no_argv(argv: object) -> int:
        raise AssertionError("a sweep must not train through argv")

    monkeypatch.setattr(training, "train_main", no_argv)
    result = sweep.run_point(values, str(tmp_path / "point"), {"episodes": 2, "hours": 0.05})
    assert result["status"] == "done", result
    assert _records(tmp_path / "point") == _records(tmp_path / "cli")
