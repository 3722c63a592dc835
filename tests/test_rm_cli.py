import json
import subprocess
import sys
from pathlib import Path

import pytest

from rewardmachines import builtin_path
from rewardmachines.cli import rm_check, rm_render

RUNNING = builtin_path("running-example")
CYCLE = "({filled_unprocessed} {empty} {filled_processed} {empty,finished})^w"


def run(
    function: object, args: list[str], capsys: pytest.CaptureFixture[str]
) -> tuple[int, str, str]:
    code = function(args)  # type: ignore[operator]
    out, err = capsys.readouterr()
    return code, out, err


def test_well_formed_machine_exits_0(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(rm_check, [RUNNING], capsys)
    assert code == 0
    assert "well-formed" in out.splitlines()[-1]
    assert out.count("  pass  ") == 9


def test_accepted_and_rejected_words(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(rm_check, [RUNNING, "--word", CYCLE], capsys)
    assert code == 0
    assert "inf-set: {Loader empty, Loader filled (unprocessed), Loader filled (processed)}" in out
    code, out, _ = run(
        rm_check, [RUNNING, "--word", "({filled_processed} {empty,finished})^w"], capsys
    )
    assert code == 1
    assert "rejected: inf-set is not in 𝓕" in out
    code, out, _ = run(rm_check, [RUNNING, "--word", "{empty} {empty,error}"], capsys)
    assert code == 0
    assert "passed terminal states: Error" in out
    code, out, _ = run(rm_check, [RUNNING, "--word", "{filled_unprocessed}"], capsys)
    assert code == 1


def test_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(rm_check, [RUNNING, "--json", "--word", CYCLE], capsys)
    payload = json.loads(out)
    assert code == 0
    assert payload["well_formed"] is True
    assert payload["word"]["accepted"] is True
    assert payload["word"]["inf_set"] == [
        "Loader empty",
        "Loader filled (unprocessed)",
        "Loader filled (processed)",
    ]


def test_failed_check_exits_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    machine = tmp_path / "m.rm"
    machine.write_text("propositions a\ninitial s\ns -> s : a\n")
    code, out, _ = run(rm_check, [str(machine)], capsys)
    assert code == 1
    assert "fail  completeness: state 's' has no transition for {}" in out


@pytest.mark.parametrize(
    ("content", "args", "message"),
    [
        (None, [], "no such file"),
        ("initial s\ns -> s : a &&\n", [], "m.rm:2:13: unexpected '&'"),
        ("initial s\ns -> s : a\n", ["--word", "{zz}"], "--word:1:2: unknown proposition 'zz'"),
        ("initial s\ns -> s : a\n", ["--word", "({a}"], "not closed"),
    ],
)
def test_unreadable_input_exits_2_without_traceback(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    content: str | None,
    args: list[str],
    message: str,
) -> None:
    machine = tmp_path / "m.rm"
    if content is not None:
        machine.write_text(content)
    code, _, err = run(rm_check, [str(machine), *args], capsys)
    assert code == 2
    assert message in err.splitlines()[0]
    assert "Traceback" not in err


@pytest.mark.slow
def test_console_script_has_no_traceback(tmp_path: Path) -> None:
    bad = tmp_path / "bad.rm"
    bad.write_text("initial s\ns -> : a\n")
    result = subprocess.run(
        [sys.executable, "-c", "from rewardmachines.cli import check_main; check_main()", str(bad)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 2
    assert result.stderr.startswith(f"error: {bad}:2:6: unexpected ':'")
    assert "Traceback" not in result.stderr


def test_render_dot_without_graphviz(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import rewardmachines.render as render

    monkeypatch.setattr(render, "has_dot", lambda: False)
    out = tmp_path / "m.dot"
    code, _, _ = run(rm_render, [RUNNING, "-o", str(out)], capsys)
    assert code == 0
    source = out.read_text()
    assert "style=dashed" in source and "doublecircle" in source
    code, _, err = run(rm_render, [RUNNING, "-o", str(tmp_path / "m.svg")], capsys)
    assert code == 2
    assert "needs Graphviz's 'dot' program" in err and "apt-get install graphviz" in err


def test_render_unknown_format(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(rm_render, [RUNNING, "-o", str(tmp_path / "m.gif")], capsys)
    assert code == 2
    assert "unknown output format '.gif'" in err


def test_a_word_is_decided_where_its_run_is_deterministic(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "overlap.rm"
    path.write_text(
        "propositions p, q\nstates a, b\ninitial a\naccept {a}\n"
        "a -> a : p | q / 1\na -> b : !p & !q / 0\n"
        "b -> a : p / 0\nb -> b : p | q / 0\nb -> a : else / 0\n"
    )
    code, out, _ = run(rm_check, [str(path), "--word", "({p,q})^w"], capsys)
    assert code == 1  # the determinism check fails, and says where
    assert "fail  determinism: state 'b'" in out
    assert "accepted: inf-set is in 𝓕" in out  # the run never enters b
    code, out, _ = run(rm_check, [str(path), "--word", "{} ({p})^w"], capsys)
    assert code == 1 and "rejected: the run is not unique" in out


def test_reference_file_warnings_are_one_line_each(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "twice.txt"
    path.write_text(
        "0\n[1]\n(0,1,'a',ConstantRewardFunction(1))\n(0,1,'a|b',ConstantRewardFunction(1))\n"
    )
    rm_check([str(path)])
    err = capsys.readouterr().err
    assert f"warning: {path}:4: transition (0, 1) is given again (first on line 3)" in err
    assert "Traceback" not in err and "ReferenceFormatWarning" not in err


def test_render_into_a_missing_folder_names_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        rm_render([RUNNING, "-o", str(tmp_path / "missing" / "dir" / "m.dot")])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert f"the folder {tmp_path / 'missing' / 'dir'} does not exist" in err
    assert "Errno" not in err


def test_a_long_witness_is_cut_in_text_and_whole_in_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from gantry.cli.machine import main as machine_main

    path = tmp_path / "three-products.rm"
    root = Path(__file__).resolve().parents[1]
    cell = root / "benchmarks" / "cells" / "unseen" / "three-products.toml"
    assert machine_main([str(cell), "-o", str(path)]) == 0
    capsys.readouterr()
    code, out, _ = run(rm_check, [str(path)], capsys)
    assert code == 0
    assert max(map(len, out.splitlines())) < 600
    line = next(x for x in out.splitlines() if "language non-empty" in x)
    assert line.endswith("characters in all; --json gives them whole)")
    code, out, _ = run(rm_check, [str(path), "--json"], capsys)
    checks = {c["check"]: c for c in json.loads(out)["checks"]}
    assert len(checks["language non-empty"]["detail"]) > 1000
