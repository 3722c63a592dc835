"""``gantry-compare DIR ...``: the thesis's training figures from runs' metrics.jsonl.

Throughput against episodes, filled replay memories and observed actions (Fig.
9.20-9.22; exponential smoothing with alpha 0.005 as in the thesis's appendix, or
faster for short runs, and a 250-episode triangular window), epsilon, the episode
duration (Fig. 9.15), the Q-values of the probe states over training (Fig. 9.10-9.12)
and the replay memory's statistics at its first fill and at the end (Tables 9.5-9.14, as
Markdown). Where several runs share an approach (seeds), their mean and 95 % band
against episodes and against wall-clock time.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gantry.errors import GantryError
from gantry.experiments.settings import RunSettings
from gantry.sim.cell import action_names
from gantry.sim.config import ConfigError
from gantry.sim.env import observation_labels


def exponential_smoothing(values: Sequence[float], alpha: float = 0.005) -> NDArray[np.float64]:
    out = np.empty(len(values))
    level = values[0] if values else 0.0
    for i, v in enumerate(values):
        level = alpha * v + (1 - alpha) * level
        out[i] = level
    return out


def triangular(values: Sequence[float], window: int = 250) -> NDArray[np.float64]:
    half = max(1, window // 2)
    weights = np.concatenate([np.arange(1, half + 1), np.arange(half - 1, 0, -1)]).astype(float)
    weights /= weights.sum()
    padded = np.pad(np.asarray(values, float), (len(weights) // 2, len(weights) // 2), mode="edge")
    return np.convolve(padded, weights, mode="valid")[: len(values)]


def smoothing_alpha(n: int) -> float:
    """The thesis's alpha (0.005) for its 8,700-episode runs; for a shorter run one that
    follows it (a time constant of a tenth of the run), so that the curve of a
    300-episode run is not still near its first episodes' level at its end."""
    return max(THESIS_ALPHA, min(1.0, 10.0 / max(n, 1)))


#: The thesis appendix's exponential smoothing.
THESIS_ALPHA = 0.005


class RunError(GantryError):
    """A run folder whose metrics cannot be read; the message names the file and line."""


def read_runs(dirs: Sequence[str]) -> dict[str, list[dict[str, Any]]]:
    """Each run's metrics by its folder name, or by the folder as given where two
    runs share a name."""
    names = [Path(d).name for d in dirs]
    runs = {}
    for d, name in zip(dirs, names, strict=True):
        label = d if names.count(name) > 1 else name
        runs[label] = read_metrics(Path(d))
    return runs


def run_settings(run: Path) -> dict[str, Any]:
    """What the seeds view groups a run by: approach, preset and cell ({} if unknown)."""
    try:
        settings = json.loads((run / "settings.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(settings, dict):
        return {}
    cell = settings.get("cell")
    name = None
    if isinstance(cell, dict) and isinstance(cell.get("toml"), str):
        with contextlib.suppress(tomllib.TOMLDecodeError):  # the kept cell file's name
            name = tomllib.loads(cell["toml"]).get("name")
    return {**settings, "cell_name": name}


def read_metrics(run: Path) -> list[dict[str, Any]]:
    path = run / "metrics.jsonl"
    if not path.is_file():
        raise RunError(f"{run}: no metrics.jsonl")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise RunError(f"{path}: not a text file") from None
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line:
            continue
        try:
            row = json.loads(line)
        except ValueError:
            raise RunError(f"{path}:{number}: not a JSON line (a truncated write?)") from None
        if not isinstance(row, dict) or "episode" not in row or "throughput" not in row:
            raise RunError(f"{path}:{number}: not an episode record")
        rows.append(row)
    if not rows:
        raise RunError(f"{path}: no episodes")
    return rows


def plot(runs: dict[str, list[dict[str, Any]]], out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    written = []
    # one colour per run in every figure, for both of its smoothings
    colour = {run: f"C{i % 10}" for i, run in enumerate(runs)}
    for x_key, x_label, name in (
        ("episode", "episode", "throughput_vs_episodes.png"),
        ("memory_fills", "filled replay memories", "throughput_vs_memory_fills.png"),
        ("actions_total", "observed actions", "throughput_vs_actions.png"),
    ):
        fig, ax = plt.subplots(figsize=(8, 4.5))
        every_x: list[float] = []
        for run, rows in runs.items():
            x = [r[x_key] for r in rows]
            every_x += x
            y = [r["throughput"] for r in rows]
            window = min(TRIANGULAR_WINDOW, max(2, len(y) // 4))
            marker = "o" if len(y) < SHORT_RUN else None
            alpha = smoothing_alpha(len(y))
            ax.plot(
                x,
                exponential_smoothing(y, alpha),
                color=colour[run],
                marker=marker,
                label=f"{run} (exp. smoothing {alpha:.3g})",
            )
            ax.plot(
                x,
                triangular(y, window),
                color=colour[run],
                linestyle=":",
                label=f"{run} (triangular, {window})",
            )
        _readable_x(ax, every_x)
        written.append(
            _save(
                fig,
                ax,
                f"Training throughput against {x_label}",
                x_label,
                "throughput per hour",
                out / name,
            )
        )
    for key, label, name, title in (
        ("epsilon", "epsilon", "epsilon.png", "Exploration rate epsilon"),
        (
            "duration",
            "simulated episode duration (s)",
            "episode_duration.png",
            "Simulated duration of each episode",
        ),
    ):
        fig, ax = plt.subplots(figsize=(8, 4))
        every_x = []
        for run, rows in runs.items():
            x = [r["episode"] for r in rows]
            every_x += x
            marker = "o" if len(x) < SHORT_RUN else None
            ax.plot(x, [r[key] for r in rows], color=colour[run], marker=marker, label=run)
        _readable_x(ax, every_x)
        written.append(_save(fig, ax, title, "episode", label, out / name))
    written += plot_q_values(runs, out)
    return written


def groups(
    runs: dict[str, list[dict[str, Any]]], settings: dict[str, dict[str, Any]]
) -> dict[str, list[str]]:
    """The runs that differ in their seed alone, per configuration that has two or
    more: the seeds whose mean and band the seeds view draws. A group is named by its
    approach, preset and cell, and by the settings that set it apart where two share
    those."""
    found: dict[str, list[str]] = {}
    named: dict[str, dict[str, Any]] = {}
    for run in runs:
        s = settings.get(run, {})
        dqn = {k: v for k, v in s.get("dqn", {}).items() if k != "seed"}
        identity = json.dumps({**s, "dqn": dqn, "cell_name": None}, sort_keys=True, default=str)
        found.setdefault(identity, []).append(run)
        named[identity] = {**dqn, "_label": _label(s)}
    labels: dict[str, str] = {}
    for identity, config in named.items():
        label = config["_label"]
        rivals = [c for i, c in named.items() if i != identity and c["_label"] == label]
        if rivals:
            apart = sorted(k for k in config if any(c.get(k) != config[k] for c in rivals))
            label += " (" + ", ".join(f"{k}={config[k]}" for k in apart[:3]) + ")"
        labels[identity] = label
    return {labels[i]: members for i, members in found.items() if len(members) > 1}


def _label(settings: dict[str, Any]) -> str:
    parts = (settings.get("approach"), settings.get("preset"), settings.get("cell_name"))
    return " ".join(str(p) for p in parts if p) or "runs"


def band(curves: Sequence[NDArray[np.float64]]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mean over runs and the half-width of its 95 % interval (Student's t), on the
    length all runs share."""
    from gantry.experiments.sweep import T975  # the sweep report's quantiles, so both agree

    n = min(len(c) for c in curves)
    stacked = np.vstack([c[:n] for c in curves])
    mean = stacked.mean(axis=0)
    k = len(curves)
    t = T975[k - 2] if k - 1 <= len(T975) else 1.96
    half = t * stacked.std(axis=0, ddof=1) / np.sqrt(k)
    return mean, half


def plot_seeds(
    runs: dict[str, list[dict[str, Any]]], settings: dict[str, dict[str, Any]], out: Path
) -> list[Path]:
    """Per approach with two or more runs: each run smoothed, then their mean and 95 %
    band, against episodes and against wall-clock minutes (on a common grid)."""
    import matplotlib.pyplot as plt

    written: list[Path] = []
    found = groups(runs, settings)
    if not found:
        return written
    for axis, x_label, name in (
        ("episode", "episode", "seeds_throughput_vs_episodes.png"),
        ("wall", "wall-clock minutes of training", "seeds_throughput_vs_wall_clock.png"),
    ):
        fig, ax = plt.subplots(figsize=(8, 4.5))
        for i, (key, members) in enumerate(found.items()):
            curves, xs = [], []
            for run in members:
                rows = runs[run]
                y = exponential_smoothing(
                    [r["throughput"] for r in rows], smoothing_alpha(len(rows))
                )
                if axis == "episode":
                    x = np.array([r["episode"] for r in rows], float)
                else:
                    x = np.cumsum([r.get("wall_seconds", 0.0) for r in rows]) / 60
                curves.append(y)
                xs.append(x)
            if axis == "episode":
                grid = xs[int(np.argmin([len(x) for x in xs]))]
            else:  # each run's curve read at the same minutes, up to the shortest run's
                grid = np.linspace(0.0, min(x[-1] for x in xs), 200)
                curves = [np.interp(grid, x, y) for x, y in zip(xs, curves, strict=True)]
            mean, half = band(curves)
            colour = f"C{i % 10}"
            ax.plot(grid[: len(mean)], mean, color=colour, label=f"{key}: mean of {len(members)}")
            ax.fill_between(
                grid[: len(mean)],
                mean - half,
                mean + half,
                color=colour,
                alpha=0.25,
                label=f"{key}: 95 % band",
            )
        title = f"Training throughput over seeds against {x_label}"
        written.append(_save(fig, ax, title, x_label, "throughput per hour (smoothed)", out / name))
    return written


#: The thesis's triangular window, in episodes (shorter runs get a quarter of their length).
TRIANGULAR_WINDOW = 250
#: Runs with fewer episodes than this are drawn with a marker at each episode.
SHORT_RUN = 50


def _save(fig: Any, ax: Any, title: str, x_label: str, y_label: str, path: Path) -> Path:
    """Title, axis labels and legend, then the figure written to ``path`` and closed."""
    import matplotlib.pyplot as plt

    ax.set_title(title)
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _readable_x(ax: Any, x: Sequence[float]) -> None:
    """A run whose x values are all one (a single episode, a memory never filled) gets a
    visible axis instead of a collapsed one."""
    if x and min(x) == max(x):
        ax.set_xlim(min(x) - 1, max(x) + 1)


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text).strip("_")


def plot_q_values(runs: dict[str, list[dict[str, Any]]], out: Path) -> list[Path]:
    """One figure per run and probe state: the Q-value of every action over training."""
    import matplotlib.pyplot as plt

    written = []
    for run, rows in runs.items():
        probed = [r for r in rows if r.get("probe_q")]
        if not probed:
            continue
        for probe in probed[0]["probe_q"]:
            values = np.array([r["probe_q"][probe] for r in probed])
            names = action_names((values.shape[1] - 5) // 2)
            fig, ax = plt.subplots(figsize=(8, 4.5))
            for a in range(values.shape[1]):
                ax.plot([r["episode"] for r in probed], values[:, a], label=names[a])
            ax.set_xlabel("episode")
            ax.set_ylabel("Q-value")
            ax.set_title(f"{run}: {probe}")
            ax.legend(fontsize=7, ncol=3)
            fig.tight_layout()
            path = out / f"q_values_{_slug(run)}_{_slug(probe)}.png"
            fig.savefig(path, dpi=120)
            plt.close(fig)
            written.append(path)
    return written


def describe_state(env_state: Sequence[float], labels: Sequence[str]) -> dict[str, str]:
    """An observation's one-hot groups as readable fields (location, grippers, stations)."""
    fields: dict[str, str] = {}
    for value, label in zip(env_state, labels, strict=True):
        key, _, option = label.partition("=")
        if option:
            if value >= 0.5:
                fields[key] = option.replace("_", " ")
        else:
            fields[key] = "yes" if value >= 0.5 else "no"
    return fields


def memory_tables(run_dir: Path) -> str | None:
    """Markdown tables of a run's memory_stats.json (None: the run has none)."""
    path = run_dir / "memory_stats.json"
    if not path.exists():
        return None
    stats = json.loads(path.read_text())
    settings = RunSettings.read(run_dir)
    machine = settings.approach != "basic"  # inputs carry a machine state
    labels = observation_labels(settings.cell_config(), include_grippers=not machine)
    counts = ["this input", "all machine states"] if machine else ["count"]
    lines = [f"# Replay memory of {run_dir.name}", ""]
    for moment, title in (("first_fill", "first full memory"), ("end", "end of training")):
        if moment not in stats:
            continue
        m = stats[moment]
        lines += [
            f"## {title} (episode {m['episode']})",
            "",
            f"{m['size']:,} experiences, {m['distinct_inputs']:,} distinct inputs, "
            f"{m['distinct_env_states']:,} distinct environment states.",
            "",
        ]
        rows = [describe_state(t["env_state"], labels) for t in m["top"]]
        keys = list(rows[0]) if rows else []
        lines.append("| " + " | ".join([*keys, *counts]) + " |")
        lines.append("|" + "---|" * (len(keys) + len(counts)))
        for fields, t in zip(rows, m["top"], strict=True):
            cells = [fields.get(k, "") for k in keys] + [f"{t['count_single_input']:,}"]
            if machine:
                cells.append(f"{t['count_all_machine_states']:,}")
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="gantry-compare", description=__doc__)
    parser.add_argument("dirs", nargs="+", help="run directories (with metrics.jsonl)")
    parser.add_argument("--out", default="out/compare")
    args = parser.parse_args(argv)
    try:
        runs = read_runs(args.dirs)
    except (RunError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        print(f"error: --out {out} is a file, not a folder", file=sys.stderr)
        return 2
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        print(f"error: --out {out}: {error.strerror}", file=sys.stderr)
        return 2
    settings = {label: run_settings(Path(d)) for d, label in zip(args.dirs, runs, strict=True)}
    for path in plot(runs, out) + plot_seeds(runs, settings, out):
        print(f"wrote {path}")
    for label, rows in runs.items():
        if not any(r.get("probe_q") for r in rows):
            print(
                f"note: no Q-value figure for {label}: its metrics hold no probe states "
                "(the probe states are the thesis cell's, Fig. 9.10-9.12)"
            )
    for d, label in zip(args.dirs, runs, strict=True):
        try:
            tables = memory_tables(Path(d))
        except ConfigError as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
        if tables is not None:
            path = out / f"memory_{_slug(label)}.md"
            path.write_text(tables, encoding="utf-8")
            print(f"wrote {path}")
    return 0
