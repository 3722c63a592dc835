"""Summarise gantry-train/gantry-eval runs as the Markdown table of docs/results.md.

Run: ``python benchmarks/results_table.py RUN_DIR ...`` (each with settings.json,
metrics.jsonl and evaluation.json). The wall clock is read from GNU time's ``%e s wall``
line at the end of ``RUN_DIR.train.log``, plus ``RUN_DIR.resume*.train.log`` for a run
continued with ``--resume``; without such lines it is summed over the episodes.
"""

from __future__ import annotations

import json
import re
import statistics
import sys
from pathlib import Path

from gantry.experiments.settings import RunSettings


def summary(run: Path) -> dict[str, object]:
    settings = RunSettings.read(run)
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines() if line]
    evaluation = json.loads((run / "evaluation.json").read_text())
    app = [r for r in rows if r["application_updated"]]
    last_app = app[-1] if app else None
    first_delivery = next((r["episode"] for r in rows if r["throughput"] > 0), None)
    failure = next((r for r in rows if r["first_failure_episode"] is not None), None)
    memory_path = run / "memory_stats.json"
    memory = json.loads(memory_path.read_text()) if memory_path.exists() else {}
    wall_minutes = sum(r["wall_seconds"] for r in rows) / 60
    logs = [run.with_name(run.name + ".train.log")]
    logs += sorted(run.parent.glob(run.name + ".resume*.train.log"))
    # every part of the run must be timed, or the sum would leave one out
    timed = [
        re.findall(r"^([0-9.]+) s wall", log.read_text(), flags=re.MULTILINE)
        if log.exists()
        else []
        for log in logs
    ]
    if all(timed):
        wall_minutes = sum(float(lines[-1]) for lines in timed) / 60
    return {
        "run": run.name + (f" ({settings.cell['source']})" if settings.cell else ""),
        "approach": settings.approach
        + (f" ({settings.preset})" if settings.preset != "thesis" else "")
        + (", tabular" if settings.learner == "tabular" else "")
        + (", exact CRM" if settings.crm == "exact" else "")
        + (", Double DQN" if settings.dqn.double_dqn else ""),
        "episodes": len(rows),
        "wall_minutes": wall_minutes,
        "app_episode": last_app["episode"] if last_app else None,
        # episodes' own time: checkpoint writes between episodes are not counted
        "app_minutes": sum(r["wall_seconds"] for r in rows[: last_app["episode"] + 1]) / 60
        if last_app
        else None,
        "app_actions": last_app["actions_total"] if last_app else None,
        "app_experiences": last_app["experiences_total"] if last_app else None,
        "first_delivery": first_delivery,
        "first_failure": failure["first_failure_episode"] if failure else None,
        "first_failure_epsilon": rows[failure["first_failure_episode"]]["epsilon"]
        if failure
        else None,
        "validation": evaluation["episodes"]["agent"]["throughput_mean"],
        "validation_sd": evaluation["episodes"]["agent"]["throughput_sd"],
        "vs_greedy": evaluation["paired"]["greedy"],
        "vs_optimal": evaluation["paired"].get("optimal-cycle"),  # cells without a bound
        "long_run": evaluation["long_run"]["failures"]["agent"]["throughput"],
        "long_run_no_failures": evaluation["long_run"]["no failures"]["agent"]["throughput"],
        "meets_muller": evaluation["long_run"]["failures"].get("meets_muller"),
        "cycle": evaluation["cycle"],
        "first_fill_episode": memory.get("first_fill", {}).get("episode"),
        # distinct inputs: environment state with machine state, as the thesis counts
        "distinct_first_fill": memory.get("first_fill", {}).get("distinct_inputs"),
        "distinct_end": memory.get("end", {}).get("distinct_inputs"),
    }


def _paired(p: object) -> str:
    if p is None:
        return "—"
    assert isinstance(p, dict)
    return f"{p['mean_difference']:+.2f} ({p['standard_error']:.2f})"


def main() -> None:
    runs = [summary(Path(d)) for d in sys.argv[1:]]
    print(
        "| run | episodes | wall min | validation /h (sd) | − greedy (se) | − optimal cycle (se) "
        "| 10 h run /h | 10 h, no failures /h | app. model episode | "
        "app. model after min | "
        "actions | experiences | first delivery | first failure (ε) | trace meets 𝓕 | "
        "memory full at | distinct states in memory (first fill / end) |"
    )
    print("|" + "---|" * 17)
    for r in runs:
        eps = (
            f"{r['first_failure']} ({r['first_failure_epsilon']:.2f})"
            if r["first_failure"] is not None
            else "—"
        )
        cells = [
            str(r["run"]),
            str(r["episodes"]),
            f"{r['wall_minutes']:.1f}",
            f"{r['validation']:.2f} ({r['validation_sd']:.1f})",
            _paired(r["vs_greedy"]),
            _paired(r["vs_optimal"]),
            f"{r['long_run']:.2f}",
            f"{r['long_run_no_failures']:.2f}",
            str(r["app_episode"]),
            "—" if r["app_minutes"] is None else f"{r['app_minutes']:.1f}",
            f"{r['app_actions']:,}" if r["app_actions"] is not None else "—",
            f"{r['app_experiences']:,}" if r["app_experiences"] is not None else "—",
            "—" if r["first_delivery"] is None else str(r["first_delivery"]),
            eps,
            "—" if r["meets_muller"] is None else str(r["meets_muller"]),
            "—" if r["first_fill_episode"] is None else str(r["first_fill_episode"]),
            f"{r['distinct_first_fill'] or '—'} / {r['distinct_end'] or '—'}",
        ]
        print("| " + " | ".join(cells) + " |")
    by_approach: dict[str, list[float]] = {}
    for r in runs:
        by_approach.setdefault(str(r["approach"]), []).append(float(r["validation"]))  # type: ignore[arg-type]
    print()
    for approach, values in by_approach.items():
        sd = statistics.pstdev(values) if len(values) > 1 else 0.0
        mean = statistics.fmean(values)
        print(
            f"- {approach}: validation mean over {len(values)} seed(s) {mean:.2f} /h, sd {sd:.2f}"
        )


if __name__ == "__main__":
    main()
