"""``gantry-sweep``: many trainings and evaluations from one sweep file, on this
machine's cores (the default) or on Ray (``--ray``), resumable, with a report.

A sweep file (TOML) names the points::

    name = "fast, ten seeds"
    [train]                   # every point's values (gantry-train's options)
    approach = "adjusted"
    preset = "fast"
    episodes = 600            # or actions = 150000, or minutes = 3 (wall clock: varies by machine)
    [train.dqn]               # any DQNConfig field (gantry-train --set)
    learning_rate = 0.001
    [grid]                    # lists: every combination
    seed = [0, 1, 2]
    cell = ["thesis", "flow-line"]
    [[points]]                # single points besides the grid (optional; name optional)
    name = "basic-0"
    approach = "basic"
    [evaluate]
    episodes = 100            # gantry-eval's --episodes and --hours
    hours = 10

Each point trains with ``gantry-train`` and is evaluated with ``gantry-eval``, in a
folder of DIR named after its values. ``DIR/sweep.json`` holds the expanded sweep: a
second sweep is never run into the same DIR. Rerunning skips evaluated points and
resumes interrupted ones from their checkpoints; a failed point is reported with its
error and the others go on. ``gantry-sweep --report DIR`` tabulates the points per group
(the same values but the seed): mean, sd and 95 % confidence interval over seeds, and
the paired differences against the baselines on the same evaluation episodes.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import dataclasses
import hashlib
import itertools
import json
import math
import os
import signal
import statistics
import sys
import time
import tomllib
import traceback
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from gantry.errors import INTERRUPTED, GantryError
from gantry.experiments.options import extra_missing
from gantry.experiments.spec import BUDGETS, RunSpec, SpecError, choices, kinds
from gantry.sim.config import is_number

#: A point's values: a run specification's fields (the DQNConfig fields go under "dqn").
OPTIONS: dict[str, type] = kinds()
CHOICES = choices()
NAME_ORDER = (
    "approach",
    "cell",
    "preset",
    "learner",
    "crm",
    "select",
    "double_dqn",
    "load_order",
)
TOP = {"name", "train", "grid", "points", "evaluate"}
#: Two-sided 95 % quantiles of Student's t for 1-30 degrees of freedom.
T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201,
        2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074,
        2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042)  # fmt: skip


class SweepError(GantryError):
    """A sweep file or sweep folder that cannot be used; the message says where."""


@dataclasses.dataclass(frozen=True)
class Point:
    name: str
    values: dict[str, Any]

    @property
    def spec(self) -> RunSpec:
        """What the point trains."""
        return RunSpec.from_values(self.values)

    @property
    def group(self) -> str:
        """The point's values without the seed (what its seeds are averaged over)."""
        return _name({k: v for k, v in self.values.items() if k != "seed"}) or "all"


@dataclasses.dataclass(frozen=True)
class Sweep:
    name: str
    points: tuple[Point, ...]
    evaluate: dict[str, float]

    def fingerprint(self) -> str:
        body = json.dumps(self.to_json(), sort_keys=True).encode()
        return hashlib.sha256(body).hexdigest()[:16]

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "points": [{"name": p.name, "values": p.values} for p in self.points],
            "evaluate": self.evaluate,
        }


# ====================================================================== the sweep file


def load_sweep(path: Path) -> Sweep:
    """The expanded, validated sweep of a sweep file."""
    try:
        data = tomllib.loads(path.read_text("utf-8"))
    except OSError as error:
        raise SweepError(f"{path}: cannot be read: {error.strerror}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise SweepError(f"{path}: not valid TOML: {error}") from None
    unknown = sorted(set(data) - TOP)
    if unknown:
        raise SweepError(f"{path}: {unknown[0]}: unknown key; allowed: {', '.join(sorted(TOP))}")
    base = _values(data.get("train", {}), f"{path}: train", path.parent)
    grid = data.get("grid", {})
    if not isinstance(grid, dict):
        raise SweepError(f"{path}: grid: must be a table of lists")
    axes: list[tuple[str, list[Any]]] = []
    for key, values in grid.items():
        if key == "dqn":
            if not isinstance(values, dict):
                raise SweepError(f"{path}: grid.dqn: must be a table of lists")
            axes += [(f"dqn.{k}", v) for k, v in values.items()]
        else:
            axes.append((key, values))
    for key, values in axes:
        if not isinstance(values, list) or not values:
            raise SweepError(f"{path}: grid.{key}: must be a non-empty list, not {values!r}")
    raw_points: list[tuple[str | None, dict[str, Any]]] = []
    for combo in itertools.product(*(values for _, values in axes)) if axes else [()]:
        point: dict[str, Any] = json.loads(json.dumps(base))
        for (key, _), value in zip(axes, combo, strict=True):
            if key.startswith("dqn."):
                point.setdefault("dqn", {})[key[4:]] = value
            else:
                point[key] = value
        raw_points.append((None, point))
    extra = data.get("points", [])
    if not isinstance(extra, list) or not all(isinstance(p, dict) for p in extra):
        raise SweepError(f"{path}: points: must be an array of tables ([[points]])")
    if extra and not axes and "grid" not in data:
        raw_points = []  # only the listed points
    for i, table in enumerate(extra):
        table = dict(table)
        name = table.pop("name", None)
        if name is not None and not (isinstance(name, str) and name and "/" not in name):
            raise SweepError(f"{path}: points[{i}].name: must be a folder name, not {name!r}")
        merged: dict[str, Any] = json.loads(json.dumps(base))
        given = _values(table, f"{path}: points[{i}]", path.parent)
        dqn = {**merged.get("dqn", {}), **given.pop("dqn", {})}
        merged.update(given)
        if dqn:
            merged["dqn"] = dqn
        raw_points.append((name, merged))
    points: list[Point] = []
    for i, (name, raw) in enumerate(raw_points):
        where = f"{path}: point {name or i + 1}"
        checked = _values(raw, where, path.parent)
        _complete(checked, where)
        points.append(Point(name or _name(checked), checked))
    names = [p.name for p in points]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise SweepError(f"{path}: two points are the same ({twice[0]}); give them names")
    evaluate = data.get("evaluate", {})
    if not isinstance(evaluate, dict) or set(evaluate) - {"episodes", "hours"}:
        raise SweepError(f"{path}: evaluate: allowed keys are episodes and hours")
    episodes, hours = evaluate.get("episodes", 100), evaluate.get("hours", 10.0)
    if not isinstance(episodes, int) or isinstance(episodes, bool) or episodes < 2:
        raise SweepError(f"{path}: evaluate.episodes: must be an integer of at least 2")
    if not is_number(hours) or not 0 < hours < math.inf:
        raise SweepError(f"{path}: evaluate.hours: must be a positive number")
    name = data.get("name", path.stem)
    return Sweep(str(name), tuple(points), {"episodes": episodes, "hours": float(hours)})


def _values(table: Any, where: str, folder: Path) -> dict[str, Any]:
    """A table of point values, type-checked (cells resolved against ``folder``)."""
    from gantry.sim.cellfile import resolve_cell
    from gantry.sim.config import ConfigError
    from rl.dqn import override_value

    if not isinstance(table, dict):
        raise SweepError(f"{where}: must be a table, not {table!r}")
    out: dict[str, Any] = {}
    for key, value in table.items():
        if key == "dqn":
            if not isinstance(value, dict):
                raise SweepError(f"{where}: dqn: must be a table of DQNConfig fields")
            out["dqn"] = {}
            for field, v in value.items():
                try:
                    out["dqn"][field] = override_value(field, v)
                except ValueError as error:
                    raise SweepError(f"{where}: dqn.{field}: {error}") from None
            continue
        if key not in OPTIONS:
            raise SweepError(
                f"{where}: {key}: unknown key; allowed: {', '.join([*OPTIONS, 'dqn'])}"
            )
        kind = OPTIONS[key]
        ok = isinstance(value, kind) and not (kind is not bool and isinstance(value, bool))
        if kind is float:
            ok = is_number(value)
        if not ok:
            raise SweepError(f"{where}: {key}: must be a {kind.__name__}, not {value!r}")
        if key in CHOICES and value not in CHOICES[key]:
            raise SweepError(f"{where}: {key}: must be one of {', '.join(CHOICES[key])}")
        if key == "cell":
            candidate = folder / value  # a file beside the sweep file, or a shipped name
            if candidate.exists():
                value = str(candidate.resolve())  # workers may run elsewhere (Ray)
            else:
                try:
                    resolve_cell(value)
                except ConfigError as error:
                    raise SweepError(f"{where}: cell: {error}") from None
        out[key] = value
    return out


def _complete(values: dict[str, Any], where: str) -> None:
    """A point's checks: gantry-train's (:func:`gantry.experiments.training.check_spec`)
    and the sweep's own rule, that a point states its budget (an auto point may leave
    it to the preset)."""
    from gantry.experiments.training import check_spec

    values.setdefault("approach", "adjusted")
    try:
        check_spec(RunSpec.from_values(values), name=str)
    except SpecError as error:
        raise SweepError(f"{where}: {error}") from None
    given = sum(b in values for b in BUDGETS)
    if given > 1 or (given == 0 and values.get("preset") != "auto"):
        raise SweepError(
            f"{where}: needs exactly one budget: episodes, minutes or actions "
            "(preset auto: at most one)"
        )


def _name(values: dict[str, Any]) -> str:
    parts = []
    for key in NAME_ORDER:
        # Without the load order a point is named as before the option existed.
        if key in values and not (key == "load_order" and values[key] is False):
            value = values[key]
            if key == "cell":
                value = Path(str(value)).stem
            if key in ("double_dqn", "load_order"):
                value = "yes" if value else "no"
            parts.append(f"{key}-{_slug(value)}")
    for field, value in sorted(values.get("dqn", {}).items()):
        parts.append(f"{field}-{_slug(value)}")
    for key in (*BUDGETS, "seed"):
        if key in values:
            parts.append(f"{key}-{_slug(values[key])}")
    return "__".join(parts)


def _slug(value: object) -> str:
    return "".join(c if c.isalnum() or c in ".-" else "_" for c in str(value))


# ====================================================================== running


def run_point(point: dict[str, Any], folder: str, evaluate: dict[str, float]) -> dict[str, Any]:
    """Train and evaluate one point in ``folder`` (resuming where it stopped); what
    happened, never an exception. Runs in a worker process or a Ray task."""
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    status_path = out / "point.json"
    status = json.loads(status_path.read_text()) if status_path.exists() else {}
    started = time.monotonic()
    log = out / "sweep.log"
    result: dict[str, Any] = {"name": out.name, "status": "done", "error": None}
    if status.get("evaluated") and (out / "evaluation.json").exists():
        return {**result, "status": "skipped", "seconds": 0.0}
    try:
        with (
            log.open("a", encoding="utf-8") as stream,
            contextlib.redirect_stdout(stream),
            contextlib.redirect_stderr(stream),
        ):
            from gantry.experiments.training import eval_main, train

            if not status.get("trained"):
                spec = RunSpec.from_values(point)
                resume = (out / "settings.json").exists()
                if resume:  # interrupted: continue it, with the point's own budget
                    spec = spec.budget
                    print(f"== resuming {out.name}", flush=True)
                code = _trained(train, spec, out, resume)
                if code == INTERRUPTED:  # stopped by a signal: its checkpoint resumes it
                    seconds = time.monotonic() - started
                    return {**result, "status": "interrupted", "seconds": seconds}
                if code:
                    raise _Failed(f"gantry-train exited with {code}")
                status["trained"] = True
                status_path.write_text(json.dumps(status))
            code = _code(
                eval_main,
                [str(out), "--episodes", str(int(evaluate["episodes"])), "--hours",
                 str(evaluate["hours"])],
            )  # fmt: skip
            if code:
                raise _Failed(f"gantry-eval exited with {code}")
            status["evaluated"] = True
            status_path.write_text(json.dumps(status))
    except Exception as error:
        detail = _last_error(log) if isinstance(error, _Failed) else None
        with log.open("a", encoding="utf-8") as stream:
            traceback.print_exc(file=stream)
        message = str(error) + (f": {detail}" if detail else "")
        result = {**result, "status": "failed", "error": message}
    return {**result, "seconds": time.monotonic() - started}


class _Failed(RuntimeError):
    pass


def _trained(train: Callable[..., int], spec: RunSpec, out: Path, resume: bool) -> int:
    """Training's exit code; a spec it refuses is an error line in the log and 2."""
    try:
        return train(spec, out, resume=resume)
    except SpecError as error:
        print(f"gantry-train: error: {error}", file=sys.stderr)
        return 2


def _code(main: Callable[[list[str]], int], argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as stopped:  # argparse's errors
        return stopped.code if isinstance(stopped.code, int) else 2


def _last_error(log: Path) -> str | None:
    lines = [line for line in log.read_text("utf-8").splitlines() if "error" in line.lower()]
    return lines[-1].strip() if lines else None


class _Local:
    """Points in worker processes on this machine (the standard library's pool)."""

    def __init__(self, workers: int) -> None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.workers = workers
        self.stopping = False
        context = multiprocessing.get_context("spawn")
        self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=context)

    def run(
        self, jobs: list[tuple[dict[str, Any], str, dict[str, float]]]
    ) -> Iterator[dict[str, Any]]:
        from concurrent.futures import FIRST_COMPLETED, Future, wait

        # one point per worker at a time: a point handed to the pool early could not be
        # held back when the sweep is stopped
        waiting = list(jobs)
        running: set[Future[dict[str, Any]]] = set()
        try:
            while running or (waiting and not self.stopping):
                while waiting and not self.stopping and len(running) < self.workers:
                    running.add(self.pool.submit(run_point, *waiting.pop(0)))
                done, running = wait(running, return_when=FIRST_COMPLETED)
                for future in done:
                    yield future.result()
        finally:
            self.pool.shutdown(wait=True, cancel_futures=True)

    def stop(self, signum: int) -> None:
        """Start no more points; the running ones stop after their episode with a
        checkpoint (a terminal's Ctrl-C reaches the workers itself, SIGTERM is passed on)."""
        import multiprocessing

        self.stopping = True
        if signum == signal.SIGTERM:
            for child in multiprocessing.active_children():
                os.kill(child.pid, signal.SIGTERM)  # type: ignore[arg-type]


class _Ray:
    """Points as Ray tasks on a local instance or a cluster: one CPU each, or with
    ``workers`` at most that many at once, through Ray's own resources (a local
    instance of that many CPUs; on a cluster each point asks for its share of them)."""

    def __init__(self, address: str, workers: int | None = None) -> None:
        import ray

        self.ray = ray
        per_point = 1.0
        if address == "auto":
            # a local instance of this machine's cores (or of ``workers``); nothing else
            # to start
            ray.init(
                num_cpus=workers,
                include_dashboard=False,
                log_to_driver=False,
                configure_logging=False,
            )
        else:
            ray.init(address=address, log_to_driver=False, configure_logging=False)
            if workers is not None:
                per_point = max(1.0, ray.cluster_resources().get("CPU", 1) / workers)
        self.workers = workers or int(ray.cluster_resources().get("CPU", 1))
        self.remote = ray.remote(num_cpus=per_point, max_retries=0)(run_point)
        self.pending: list[Any] = []
        self.stopping = False

    def run(
        self, jobs: list[tuple[dict[str, Any], str, dict[str, float]]]
    ) -> Iterator[dict[str, Any]]:
        self.pending = [self.remote.remote(*job) for job in jobs]
        names = {ref: Path(job[1]).name for ref, job in zip(self.pending, jobs, strict=True)}
        try:
            while self.pending:
                ready, self.pending = self.ray.wait(self.pending, num_returns=1)
                try:
                    result: dict[str, Any] = self.ray.get(ready[0])
                except self.ray.exceptions.TaskCancelledError:
                    # stopped: its checkpoint, if it had started, resumes it
                    name = names[ready[0]]
                    result = {"name": name, "status": "interrupted", "error": None, "seconds": 0.0}
                yield result
        finally:
            for ref in self.pending:
                self.ray.cancel(ref, force=True)
            self.ray.shutdown()

    def stop(self, signum: int) -> None:
        """Cancel the points: a running one stops as on a second Ctrl-C, keeping its last
        checkpoint."""
        self.stopping = True
        for ref in self.pending:
            self.ray.cancel(ref)


def ray_missing() -> str | None:
    return extra_missing("--ray", "ray", "ray")


def prepare(sweep: Sweep, out: Path, source: Path) -> None:
    """Make ``out`` this sweep's folder, or refuse one that holds something else."""
    record = out / "sweep.json"
    if out.exists() and not out.is_dir():
        raise SweepError(f"--out {out} is a file, not a folder")
    if record.exists():
        try:
            held = json.loads(record.read_text())
        except (OSError, ValueError):
            raise SweepError(f"{record} cannot be read; choose another --out") from None
        if held.get("fingerprint") != sweep.fingerprint():
            raise SweepError(
                f"{out} holds another sweep ({held.get('name')!r}, from {held.get('source')}); "
                "its points differ from this sweep's: choose another --out"
            )
        return
    if out.exists() and any(out.iterdir()):
        raise SweepError(f"{out} is not empty and holds no sweep.json: choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    body = {**sweep.to_json(), "fingerprint": sweep.fingerprint(), "source": str(source)}
    temporary = record.with_suffix(".json.tmp")
    temporary.write_text(json.dumps(body, indent=2))
    os.replace(temporary, record)


def run_sweep(
    sweep: Sweep,
    out: Path,
    source: Path,
    backend: str | None,
    workers: int | None,
    quiet: bool = False,
) -> int:
    """Run every point not yet evaluated; 0 when all are done, 1 when some failed.
    ``workers``: points at a time (None: this machine's cores, or Ray's CPUs)."""
    prepare(sweep, out, source)
    out = out.resolve()  # on a cluster a Ray worker works in another folder
    jobs = [(p.values, str(out / p.name), sweep.evaluate) for p in sweep.points]
    runner: _Local | _Ray = (
        _Ray(backend, workers) if backend else _Local(workers or os.cpu_count() or 1)
    )

    def say(text: str) -> None:
        if not quiet:
            print(text, flush=True)

    where = f"Ray ({backend})" if backend else "this machine"
    say(f"sweep {sweep.name!r}: {len(jobs)} points on {where}, {runner.workers} at a time")
    started = time.monotonic()
    finished: list[dict[str, Any]] = []
    durations: list[float] = []

    def stop(signum: int, frame: object) -> None:
        again = runner.stopping
        runner.stop(signum)
        if again:
            raise KeyboardInterrupt
        say("stopping: the running points save a checkpoint after their episode (again: abort)")

    previous = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        for result in runner.run(jobs):
            finished.append(result)
            if result["status"] in ("done", "failed"):
                durations.append(result["seconds"])
            say(_progress(finished, len(jobs), runner.workers, runner.stopping, durations))
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    failed = [r["name"] for r in finished if r["status"] == "failed"]
    stopped = [r["name"] for r in finished if r["status"] == "interrupted"]
    evaluated = sum(r["status"] in ("done", "skipped") for r in finished)
    say(
        f"sweep {'stopped' if runner.stopping else 'done'} in "
        f"{_duration(time.monotonic() - started)}: {evaluated} of {len(jobs)} points evaluated"
        + (f", {len(failed)} failed: " + ", ".join(failed) if failed else "")
        + (f", {len(stopped)} stopped (rerun the sweep to resume them)" if stopped else "")
    )
    (out / "last_run.json").write_text(json.dumps(finished, indent=2))
    if failed:
        return 1
    return INTERRUPTED if runner.stopping else 0


def _progress(
    finished: list[dict[str, Any]],
    points: int,
    workers: int,
    stopping: bool,
    durations: list[float],
) -> str:
    """One line on the point just reported: how many are evaluated, failed and stopped,
    how many run and wait (or that the sweep is stopping), and the time left."""
    counts = Counter(r["status"] for r in finished)
    parts = [f"{counts['done'] + counts['skipped']}/{points} evaluated"]
    parts += [f"{counts[s]} {s}" for s in ("failed", "interrupted") if counts[s]]
    left = points - len(finished)
    if stopping:
        parts.append("stopping")
    elif left:
        running = min(left, workers)
        parts.append(f"{running} running, {left - running} waiting")
        if durations:
            time_left = statistics.fmean(durations) * math.ceil(left / workers)
            parts.append(f"about {_duration(time_left)} left")
    last = finished[-1]
    note = f": {last['error']}" if last["error"] else ""
    return f"[{', '.join(parts)}] {last['name']} {last['status']}{note}"


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    return f"{seconds / 60:.1f} min"


# ====================================================================== the report


def confidence(values: Sequence[float]) -> tuple[float, float, float]:
    """Mean, standard deviation and the half-width of the 95 % confidence interval of
    the mean (Student's t). One value has neither a spread nor an interval: both NaN."""
    mean = statistics.fmean(values)
    if len(values) < 2:
        return mean, math.nan, math.nan
    sd = statistics.stdev(values)
    df = len(values) - 1
    t = T975[df - 1] if df <= len(T975) else 1.96
    return mean, sd, t * sd / math.sqrt(len(values))


def report(out: Path) -> tuple[str, list[dict[str, Any]]]:
    """The markdown report of a sweep folder and its rows (one per group)."""
    record = out / "sweep.json"
    if not record.exists():
        raise SweepError(f"{out}: no sweep.json (not a sweep folder)")
    held = json.loads(record.read_text())
    groups: dict[str, list[tuple[str, dict[str, Any] | None]]] = {}
    for p in held["points"]:
        point = Point(p["name"], p["values"])
        evaluation = out / p["name"] / "evaluation.json"
        data = json.loads(evaluation.read_text()) if evaluation.exists() else None
        groups.setdefault(point.group, []).append((p["name"], data))
    rows: list[dict[str, Any]] = []
    missing: list[str] = []
    for group, members in groups.items():
        done = [d for _, d in members if d is not None]
        missing += [name for name, d in members if d is None]
        if not done:
            continue
        rows.append(_group_row(out, group, members, done))
    lines = _table(held, out, rows)
    if missing:
        lines += ["", f"Not evaluated (failed or not run yet): {', '.join(missing)}."]
    return "\n".join(lines) + "\n", rows


def _group_row(
    out: Path,
    group: str,
    members: list[tuple[str, dict[str, Any] | None]],
    done: list[dict[str, Any]],
) -> dict[str, Any]:
    """One group's row of the report: its evaluated seeds summarised."""
    row: dict[str, Any] = {"group": group, "seeds": len(done)}
    agent = [d["episodes"]["agent"]["throughput_mean"] for d in done]
    row["agent"] = confidence(agent)
    for against in ("greedy", "optimal-cycle"):
        diffs = [d["paired"][against]["mean_difference"] for d in done if against in d["paired"]]
        if len(diffs) == len(done):
            row[f"agent - {against}"] = confidence(diffs)
            row[f"{against} seeds ahead"] = sum(x > 0 for x in diffs)
    unguarded = [
        d["livelock_guard"]["unguarded_paired"]["greedy"]["mean_difference"]
        for d in done
        if "greedy" in d.get("livelock_guard", {}).get("unguarded_paired", {})
    ]
    if len(unguarded) == len(done):
        row["unguarded - greedy"] = confidence(unguarded)
    long = [d["long_run"]["failures"]["agent"]["throughput"] for d in done]
    row["long run"] = confidence(long)
    best = _best_bound(out / next(n for n, d in members if d is not None), done[0])
    row["bound"] = best
    row["agent share"] = confidence([a / best for a in agent])
    greedy = [d["episodes"]["greedy"]["throughput_mean"] for d in done]
    row["greedy share"] = confidence([g / best for g in greedy])
    row["long run share"] = confidence([x / best for x in long])
    greedy_long = [d["long_run"]["failures"]["greedy"]["throughput"] for d in done]
    row["greedy long run share"] = confidence([x / best for x in greedy_long])
    return row


def _table(held: dict[str, Any], out: Path, rows: list[dict[str, Any]]) -> list[str]:
    """The report's heading and its table, one line per group."""
    lines = [f"# Sweep {held['name']!r} ({out})", ""]
    evaluation = held["evaluate"]
    lines.append(
        f"Each point evaluated on {evaluation['episodes']} validation episodes and "
        f"{evaluation['hours']:g}-hour runs; per group: mean (sd) [95 % CI] over seeds; "
        "agent − baseline is each seed's paired difference on the same episodes."
    )
    lines.append("")
    guarded = any("unguarded - greedy" in row for row in rows)
    header = ["group", "seeds", "agent /h", "agent − greedy", "ahead of greedy",
              "agent − optimal cycle", f"{evaluation['hours']:g} h run /h",
              "best bound /h", "share of it: agent (greedy)",
              f"{evaluation['hours']:g} h run's share: agent (greedy)"]  # fmt: skip
    if guarded:  # runs whose agent acts with the livelock guard (gantry-eval)
        header.insert(5, "without the livelock guard − greedy")
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|" + "---|" * len(header))

    def cell(value: tuple[float, float, float] | None) -> str:
        if value is None:
            return "—"
        mean, sd, half = value
        if math.isnan(sd):
            return f"{mean:+.2f} (one seed)"
        return f"{mean:+.2f} ({sd:.2f}) [{mean - half:+.2f}, {mean + half:+.2f}]"

    for row in rows:
        n = row["seeds"]
        ahead = row.get("greedy seeds ahead")
        values = [
            row["group"],
            str(n),
            cell(row["agent"]).replace("+", ""),
            cell(row.get("agent - greedy")),
            "—" if ahead is None else f"{ahead} of {n}",
            cell(row.get("agent - optimal-cycle")),
            cell(row["long run"]).replace("+", ""),
            f"{row['bound']:.2f}",
            f"{100 * row['agent share'][0]:.1f} % ({100 * row['greedy share'][0]:.1f} %)",
            f"{100 * row['long run share'][0]:.1f} % "
            f"({100 * row['greedy long run share'][0]:.1f} %)",
        ]
        if guarded:
            values.insert(5, cell(row.get("unguarded - greedy")))
        lines.append("| " + " | ".join(values) + " |")
    return lines


def _best_bound(point: Path, evaluation: dict[str, Any]) -> float:
    """The best bound a point's evaluation gives (older evaluations: computed anew from
    the point's cell, as gantry-eval would)."""
    if "bound" in evaluation:
        return float(evaluation["bound"]["best"])
    from gantry.experiments.settings import RunSettings
    from gantry.experiments.training import bounds_of

    cell = RunSettings.read(point).cell_config()
    return float(bounds_of(cell, "optimal-cycle" in evaluation.get("baselines", ()))["best"])


def write_report(out: Path) -> str:
    text, rows = report(out)
    (out / "report.md").write_text(text, encoding="utf-8")
    with (out / "report.csv").open("w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(["group", "seeds", "measure", "mean", "sd", "ci_low", "ci_high"])
        for row in rows:
            for measure, value in row.items():
                if isinstance(value, tuple):
                    mean, sd, half = value
                    # one seed: sd and interval left empty, not a zero-width interval
                    spread = ["", "", ""] if math.isnan(sd) else [sd, mean - half, mean + half]
                    writer.writerow([row["group"], row["seeds"], measure, mean, *spread])
    return text


# ====================================================================== the command


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="gantry-sweep",
        description="Train and evaluate every point of a sweep file, on this machine's cores "
        "or on Ray; or report a sweep folder.",
    )
    p.add_argument("sweep", nargs="?", help="the sweep file (TOML; see docs/sweeps.md)")
    p.add_argument("--out", help="the sweep folder (one per sweep)")
    p.add_argument(
        "--ray",
        nargs="?",
        const="auto",
        metavar="ADDRESS",
        help="run on Ray: 'auto' (the default) starts a local instance, an address joins a "
        "cluster (needs omega-rm[ray])",
    )
    p.add_argument(
        "--workers",
        type=int,
        help="points at a time (default: this machine's cores; with --ray, Ray's CPUs)",
    )
    p.add_argument("--report", metavar="DIR", help="print and write DIR/report.md and report.csv")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    if args.report is not None:
        if args.sweep or args.out or args.ray or args.workers:
            p.error("--report takes only the sweep folder")
        try:
            print(write_report(Path(args.report)), end="")
        except SweepError as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
        return 0
    if args.sweep is None or args.out is None:
        p.error("give a sweep file and --out DIR (or --report DIR)")
    if args.workers is not None and args.workers < 1:
        p.error(f"--workers must be at least 1, not {args.workers}")
    if args.ray is not None and (problem := ray_missing()) is not None:
        p.error(problem)
    try:
        sweep = load_sweep(Path(args.sweep))
        return run_sweep(sweep, Path(args.out), Path(args.sweep), args.ray, args.workers)
    except SweepError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
