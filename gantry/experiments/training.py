"""The thesis's experiment on the gantry cell: train, evaluate and compare the three
approaches (``gantry-train``, ``gantry-eval``, ``gantry-compare``). This module is the
experiment code that joins ``gantry``, ``rewardmachines`` and ``rl``."""

from __future__ import annotations

import contextlib
import dataclasses
import itertools
import json
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from gantry.errors import INTERRUPTED, GantryError
from gantry.experiments.learners import LEARNERS, learner_class, load_application, refused
from gantry.experiments.options import APPROACHES, eval_parser, extra_missing, train_parser
from gantry.experiments.presets import (
    auto_budget,
    auto_config,
    check_preset,
    greedy_guide,
    greedy_reference,
    thesis_preset,
)
from gantry.experiments.settings import RunSettings
from gantry.experiments.spec import BUDGETS, RUN_FIELDS, RunSpec, SpecError, flag
from gantry.rm.counterfactual import GantryCounterfactuals
from gantry.rm.labelling import GantryLabelling
from gantry.rm.machine import CellNaming, machine_for, state_features
from gantry.sim.cell import CellState, GantryCell
from gantry.sim.cellfile import cell_settings
from gantry.sim.config import CellConfig, ConfigError, Distribution
from gantry.sim.env import GantryEnv
from gantry.sim.evaluation import (
    Baseline,
    EpisodeResult,
    EvalPolicy,
    cell_of,
    compare,
    play,
    summary,
)
from gantry.sim.policies import BASELINES as POLICY_SPECS
from gantry.sim.policies import evaluated_baselines, paired_baselines
from gantry.sim.progress import Progress
from rl import DQNConfig, RewardMachineEnv
from rl.dqn import TrainingDiverged, check_config, override_value
from rl.errors import RLError
from rl.seeds import episode_seed, episode_seeds
from rl.trainer import Rate, Trainer

#: What reading a run folder back raises: each package's root (a settings.json, cell,
#: checkpoint, log or model that cannot be read names its file) and the file system's.
UNREADABLE = (GantryError, RLError, OSError)
#: The options that define a run, which --resume takes from its settings.json.
#: The options a resumed run may not change (its settings.json holds them).
RUN_OPTIONS = tuple(flag(name) for name in RUN_FIELDS)
#: The files of a run folder: a folder holding any of them is never trained into anew.
RUN_FILES = ("settings.json", "metrics.jsonl", "checkpoint.pt", "application_model.pt")


def _delivered(reward: float, info: Mapping[str, Any]) -> float:
    return 1.0 if info.get("delivered") else 0.0


#: The cell's score of an episode: parts delivered per hour of simulated time.
THROUGHPUT = Rate(count=_delivered, per=3600.0)


def make_env(
    approach: str,
    crm: str | None = "thesis",
    config: CellConfig | None = None,
    machine_input: str = "one-hot",
    deadlock_guard: bool = False,
    load_order: bool = False,
) -> gym.Env[Any, int]:
    """The environment an approach learns on: the cell with its generated machine
    (grippers carried by the machine) or, for ``basic``, the plain cell (grippers seen).
    ``crm=None``: no counterfactual experiences (for acting only). ``machine_input``:
    the machine state as a one-hot (the thesis) or as the grippers' one-hot contents
    ("features", :func:`gantry.rm.machine.state_features`). ``deadlock_guard``: the action
    masks also refuse loads that leave the cell stuck (:func:`gantry.sim.cell.dead_end`).
    ``load_order``: the machine also remembers each stage's load order
    (:func:`gantry.rm.machine.cell_machine`); not for ``basic``, which has no machine."""
    config = config or CellConfig()
    if approach == "basic":
        if load_order:
            raise ValueError("load_order: the basic approach has no reward machine")
        return GantryEnv(config, include_grippers=True, deadlock_guard=deadlock_guard)
    cell = GantryEnv(config, include_grippers=False, deadlock_guard=deadlock_guard)
    labelling = GantryLabelling(config, deadlock_guard=deadlock_guard, load_order=load_order)
    return RewardMachineEnv(
        cell,
        machine_for(config, load_order),
        labelling,
        mode="adjusted" if approach == "adjusted" else "original",
        crm=crm,  # type: ignore[arg-type]
        exact=GantryCounterfactuals(cell, labelling) if crm == "exact" else None,
        state_of=lambda obs, info: info["state"],
        state_features=(
            state_features(config, load_order) if machine_input == "features" else None
        ),
        action_mask_of=labelling.action_mask,
    )


#: The states of the thesis's Fig. 9.10-9.12, whose Q-values training records: the
#: initial state; at IN with a part waiting, one gripper holding an unprocessed part and
#: both stations busy (loading again leads to an error a few steps later); the same with
#: station A failed (loading is right: B will take the part).
PROBE_STATES = {
    "initial": CellState(0.0, "IN", False, 0, ("empty", "empty"), ("empty", "empty"), 0),
    "loaded, both busy": CellState(
        0.0, "IN", True, 1, ("empty", "unprocessed"), ("in_progress", "in_progress"), 0
    ),
    "loaded, A failed": CellState(
        0.0, "IN", True, 1, ("empty", "unprocessed"), ("failed", "in_progress"), 0
    ),
}


def probe_inputs(env: gym.Env[Any, int]) -> dict[str, np.ndarray[Any, Any]]:
    """The network inputs of :data:`PROBE_STATES` for an environment of :func:`make_env`
    (two grippers; none for other cells)."""
    cell = env.env if isinstance(env, RewardMachineEnv) else env
    assert isinstance(cell, GantryEnv)
    if not cell.config.layout.is_thesis_shaped:
        return {}
    if not isinstance(env, RewardMachineEnv):
        return {name: cell.encode(state) for name, state in PROBE_STATES.items()}
    labelling = GantryLabelling(cell.config)
    return {
        name: env.observation_of(
            cell.encode(state),
            labelling.machine_state(
                tuple(cell.config.layout.content_names.index(g) for g in state.grippers)
            ),
        )
        for name, state in PROBE_STATES.items()
    }


# ====================================================================== training


def train_main(argv: Sequence[str] | None = None) -> int:
    parser = train_parser()
    args = parser.parse_args(argv)
    argv = sys.argv[1:] if argv is None else argv
    given = [o for o in RUN_OPTIONS if any(a == o or a.startswith(o + "=") for a in argv)]
    if args.resume and given:
        parser.error(
            f"--resume continues the run as its settings.json says; {', '.join(given)} "
            "cannot change it"
        )
    try:
        dqn = dqn_overrides(args.set)
    except ValueError as error:
        parser.error(f"--set: {error}")
    spec = RunSpec.from_args(args, dqn)
    try:
        return train(spec, Path(args.out), resume=args.resume, tensorboard=args.tensorboard)
    except SpecError as error:
        parser.error(str(error))


def train(spec: RunSpec, out: Path, resume: bool = False, tensorboard: bool = False) -> int:
    """Train the run ``spec`` describes in ``out`` (with ``resume``: continue the run
    there, its settings.json deciding all but the budget). Raises :class:`SpecError`,
    naming the option, where the spec cannot be trained; returns the exit code."""
    _check_spec(spec, tensorboard)
    cell: dict[str, str] | None = None
    cell_config = CellConfig()
    if spec.cell is not None:
        try:
            cell, cell_config = cell_settings(spec.cell)
        except ConfigError as error:
            raise SpecError(f"--cell: {error}") from None
    config = _train_config(spec, resume, cell_config)
    settings = RunSettings(
        approach=spec.approach,
        preset=spec.preset,
        crm=spec.crm,
        dqn=config,
        learner=spec.learner,
        minutes=spec.minutes,
        deadlock_guard=spec.preset == "auto",
        load_order=spec.load_order,
        cell=cell,
    )
    restart = rewrite = False
    if resume:
        settings, restart, rewrite, cell_config = _resumed(spec, out, config)
    else:
        _new_run_folder(out)
        settings.write(out)
    if rewrite:
        settings.write(out)
    if restart:
        for name in (*RUN_FILES[1:], "application_model.npz", "memory_stats.json"):
            (out / name).unlink(missing_ok=True)
        print(f"{out} has no checkpoint yet: its run starts again from episode 0")
    return run_training(
        out,
        settings,
        resume=resume and not restart,
        tensorboard=tensorboard,
        cell=cell_config,
    )


def check_spec(spec: RunSpec, name: Callable[[str], str] = flag) -> None:
    """The checks of a run's options that their types cannot make, for gantry-train and
    sweep files alike: :class:`SpecError` names the option as ``name(field)`` writes it
    (default: gantry-train's flag; a sweep file: the key)."""
    if (problem := check_preset(spec.approach, spec.preset)) is not None:
        raise SpecError(f"{name('preset')} {problem.removeprefix('preset ')}")
    if spec.episodes is not None and spec.episodes < 1:
        raise SpecError(f"{name('episodes')} must be at least 1, not {spec.episodes}")
    if spec.actions is not None and spec.actions < 1:
        raise SpecError(f"{name('actions')} must be at least 1, not {spec.actions}")
    if spec.minutes is not None and not (0 < spec.minutes < float("inf")):
        raise SpecError(f"{name('minutes')} must be a positive number, not {spec.minutes}")
    if spec.seed < 0:
        raise SpecError(f"{name('seed')} must be non-negative, not {spec.seed}")
    if spec.load_order and spec.approach == "basic":
        raise SpecError(f"{name('load_order')}: the basic approach has no reward machine")


def _check_spec(spec: RunSpec, tensorboard: bool) -> None:
    check_spec(spec)
    if tensorboard and (problem := tensorboard_missing()) is not None:
        raise SpecError(problem)


def _train_config(spec: RunSpec, resume: bool, cell_config: CellConfig) -> DQNConfig:
    """The run's DQNConfig from the preset, the options and the budget."""
    if spec.approach != "basic" and not resume:
        try:  # a machine too large to generate is refused before a run folder is made
            CellNaming(cell_config, spec.load_order)
        except ConfigError as error:
            raise SpecError(f"--cell: {error}") from None
    if (problem := refused(spec.learner, spec, resume)) is not None:
        raise SpecError(problem)
    if spec.preset == "auto" and not resume:
        preset = auto_config(spec.approach, cell_config)
    else:
        preset = thesis_preset(spec.approach, "thesis" if resume else spec.preset)  # type: ignore[arg-type]
    preset = dataclasses.replace(preset, **LEARNERS[spec.learner].preset_changes)
    config = dataclasses.replace(
        preset, seed=spec.seed, double_dqn=spec.double_dqn or preset.double_dqn
    )
    if spec.select is not None:
        config = dataclasses.replace(config, select=spec.select)  # type: ignore[arg-type]
    try:
        config = dataclasses.replace(config, **spec.dqn)
        check_config(config)
    except ValueError as error:
        raise SpecError(f"--set: {error}") from None
    actions = spec.actions or 0
    if spec.preset == "auto" and not (spec.episodes or spec.minutes or spec.actions):
        actions = auto_budget(config)
    elif spec.preset == "auto" and not resume and "extension_actions" not in spec.dqn:
        config = dataclasses.replace(config, extension_actions=0)  # the user's budget holds
    open_ended = spec.minutes or actions
    episodes = spec.episodes if spec.episodes is not None else (10**9 if open_ended else 8700)
    return dataclasses.replace(config, episodes=episodes, actions=actions)


def _resumed(
    spec: RunSpec, out: Path, config: DQNConfig
) -> tuple[RunSettings, bool, bool, CellConfig]:
    """The settings a resumed run continues with, whether it starts again (no
    checkpoint yet), whether its settings.json is rewritten (a new budget), and its
    cell."""
    if not (out / "settings.json").exists():
        raise SpecError(f"--resume: {out} holds no run (no settings.json)")
    # Stopped before its first checkpoint: nothing was kept, so the run starts again.
    restart = not (out / "checkpoint.pt").exists()
    try:
        settings = RunSettings.read(out)
        cell = settings.cell_config()
    except (SpecError, ConfigError) as error:
        raise SpecError(f"--resume: {error}") from None
    rewrite = any(getattr(spec, b) is not None for b in BUDGETS)
    if rewrite:  # a new budget replaces the saved one
        settings = settings.with_budget(config.episodes, config.actions, spec.minutes)
    return settings, restart, rewrite, cell


def _new_run_folder(out: Path) -> None:
    """Make ``out`` for a new run; a folder that holds a run already is refused."""
    if out.exists() and not out.is_dir():
        raise SpecError(f"--out {out} is a file, not a folder")
    held = [f for f in RUN_FILES if (out / f).exists()]
    if held:
        if "checkpoint.pt" in held:
            hint = "pass --resume to continue it"
        elif "settings.json" in held:
            hint = "it has no checkpoint yet: pass --resume to start its run again"
        else:
            hint = "it has no settings.json to resume"
        raise SpecError(
            f"{out} holds a run already ({', '.join(held)}); {hint}, or choose another --out"
        )
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise SpecError(f"--out {out}: {error.strerror}") from None


def dqn_overrides(items: Sequence[str]) -> dict[str, Any]:
    """``FIELD=VALUE`` (VALUE in JSON; a bare word is a string) as DQNConfig fields,
    checked by :func:`rl.dqn.override_value`."""
    result: dict[str, Any] = {}
    for item in items:
        field, sep, text = item.partition("=")
        if not sep:
            raise ValueError(f"{item!r} is not FIELD=VALUE")
        try:
            value = json.loads(text)
        except ValueError:
            value = text
        result[field] = override_value(field, value)
    return result


def run_training(
    out: Path,
    settings: RunSettings,
    resume: bool = False,
    every: int = 10,
    tensorboard: bool = False,
    cell: CellConfig | None = None,
) -> int:
    """Train the run that ``settings`` (as settings.json holds it) describe in ``out``,
    for its episodes, actions or minutes: a progress bar on a terminal, else a line
    every ``every`` episodes (0: neither); with ``tensorboard``, the episodes' figures
    also go to ``out/tensorboard``. ``cell``: the run's cell where the caller has read
    it already (else it is read from ``settings``). Returns the exit code."""
    config, minutes = settings.dqn, settings.minutes
    trainer = _trainer(out, settings, cell)
    if resume:
        try:
            trainer.resume()
        except UNREADABLE as error:
            print(f"error: {out}: cannot resume: {error}", file=sys.stderr)
            return 2
    # a wall-clock budget is the run's total, as --episodes is: a resumed run gets what
    # its earlier episodes left
    budget = minutes * 60 - spent_seconds(out, trainer.episode) if minutes else None
    if budget is not None and budget <= 0:
        trainer.stop_requested = True
    # by episodes, or by seconds when a wall-clock budget ends the run
    progress = Progress(
        max(budget, 0.0) if budget is not None else config.episodes - trainer.episode,
        unit="s" if minutes else "episode",
        description=out.name,
        every=every,
    )
    board = _tensorboard(out, trainer.episode) if tensorboard else None
    report = _EpisodeReport(trainer, progress, board, budget, by_seconds=bool(minutes))
    try:
        trainer.train(on_episode=report)
    except TrainingDiverged as error:
        print(f"error: {out}: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        kept = (
            "keeps its last checkpoint"
            if (out / "checkpoint.pt").exists()
            else "has no checkpoint yet (--resume starts it again)"
        )
        print(f"\naborted: {out} {kept}", file=sys.stderr)
        return INTERRUPTED
    finally:
        progress.close()
        if board is not None:
            board.close()
    return _ending(out, trainer, every)


class _EpisodeReport:
    """What a run does after each episode: spend its wall-clock budget, log to
    TensorBoard, and show its progress."""

    def __init__(
        self,
        trainer: Trainer,
        progress: Progress,
        board: Any,
        budget: float | None,
        by_seconds: bool,
    ) -> None:
        self.trainer, self.progress, self.board = trainer, progress, board
        self.budget, self.by_seconds = budget, by_seconds
        # the budget is spent by the episodes' own wall_seconds, the measure a resume
        # reads back (spent_seconds): a run stopped by its minutes stays stopped on --resume
        self.used = 0.0
        self.started = self.last_tick = time.monotonic()
        self.reviewed: list[float] = []

    def __call__(self, record: dict[str, Any]) -> None:
        trainer, reviewed = self.trainer, self.reviewed
        now = time.monotonic()
        self.used += float(record.get("wall_seconds", 0.0))
        if self.budget is not None and self.used >= self.budget:
            trainer.stop_requested = True
        if "review_throughput" in record:
            reviewed.append(record["review_throughput"])
        if self.board is not None:
            for key in ("throughput", "return", "epsilon", "loss", "errors", "review_throughput"):
                if isinstance(record.get(key), int | float):
                    self.board.add_scalar(f"train/{key}", record[key], record["episode"])
        started = self.started
        self.progress.update(
            now - self.last_tick if self.by_seconds else 1,
            line=lambda: (
                f"episode {record['episode']:5d}  throughput {record['throughput']:6.1f}/h  "
                + (f"review {reviewed[-1]:6.1f}/h (best {max(reviewed):.1f})  " if reviewed else "")
                + f"epsilon {record['epsilon']:.3f}  experiences {record['experiences_total']:,}  "
                f"{now - started:6.0f} s"
            ),
            postfix={
                "episode": record["episode"],
                "throughput": f"{record['throughput']:.1f}/h",
                "epsilon": f"{record['epsilon']:.3f}",
            },
            last=trainer.stop_requested,
        )
        self.last_tick = now


def _trainer(out: Path, settings: RunSettings, cell: CellConfig | None) -> Trainer:
    """The trainer of the run: its learner, environments, probes, review and guide."""
    config = settings.dqn
    if cell is None:
        cell = settings.cell_config()
    guard, order = settings.deadlock_guard, settings.load_order
    env = make_env(settings.approach, settings.crm, cell, config.machine_input, guard, order)
    # Model selection by evaluation plays the continuing cell without CRM, as gantry-eval
    # does, but without its livelock guard: the kept model must be good on its own.
    review_env = make_env(
        "basic" if settings.approach == "basic" else "adjusted",
        None,
        cell,
        config.machine_input,
        guard,
        order,
    )
    learner = learner_class(settings.learner)
    reference = (
        greedy_reference(cell, config.review_episodes + config.confirm_episodes)
        if config.select == "evaluate"
        else None
    )
    trainer = Trainer(
        env,
        config,
        out,
        score=THROUGHPUT,
        probes=probe_inputs(env),
        review_env=review_env,
        guide=greedy_guide if config.guide_probability or config.demonstration_weight else None,
        reference=reference,
        learner=learner,
    )
    return trainer


def _ending(out: Path, trainer: Trainer, every: int) -> int:
    """What a run says when its training stops, and its exit code."""
    if trainer.interrupted:
        # not 0: a script's next step (gantry-eval, a sweep) must not take it for finished
        print(
            f"stopped after episode {trainer.episode}: {out} keeps its checkpoint; "
            f"gantry-train --resume --out {out} continues it",
            file=sys.stderr,
        )
        return INTERRUPTED
    if every:
        print(f"stopped after episode {trainer.episode}; application model and checkpoint in {out}")
    if (verdict := selection_text(trainer.selection())) is not None:
        print(verdict, file=sys.stderr if verdict.startswith("WARNING") else sys.stdout)
    return 0


def selection_text(selection: dict[str, Any]) -> str | None:
    """What a run says of its kept model against greedy on its review episodes
    (selection.json), or None where it was not paired."""
    if "difference" not in selection:
        return None
    n = selection["review_episodes"]
    figures = (
        f"{selection['difference']:+.2f} parts/h (standard error "
        f"{selection['standard_error']:.2f}, {selection['wins']} wins of {n})"
    )
    longer = ""
    if selection.get("extended"):
        longer = f" (training went on past its action budget, to {selection['actions_total']:,})"
    test, beats = f"its {n} review episodes", selection["beats_reference"]
    if (confirmation := selection.get("confirmation")) is not None and "difference" in confirmation:
        m, k = confirmation["episodes"], len(confirmation["candidates"])
        test = f"{m} further review episodes" + (
            f", the best of {k} candidates on them" if k > 1 else ""
        )
        beats = confirmation["beats_reference"]
        figures = (
            f"{confirmation['difference']:+.2f} parts/h (standard error "
            f"{confirmation['standard_error']:.2f}, {confirmation['wins']} wins of {m}; "
            f"on its {n} review episodes {selection['difference']:+.2f})"
        )
    if beats:
        return f"the kept model beats greedy on {test}{longer}: {figures}"
    return (
        f"WARNING: the kept model does NOT beat greedy on {test}"
        f"{longer}: {figures}; greedy is the better policy for this cell until a longer "
        "run does"
    )


def spent_seconds(out: Path, episodes: int) -> float:
    """The training wall clock of a run's first ``episodes`` episodes (their
    ``wall_seconds`` in metrics.jsonl; ``resume`` has checked those lines)."""
    path = out / "metrics.jsonl"
    if episodes <= 0 or not path.is_file():
        return 0.0
    total = 0.0
    with path.open(encoding="utf-8") as handle:
        for line in handle:
            record = json.loads(line)
            if record["episode"] < episodes:
                total += float(record.get("wall_seconds", 0.0))
    return total


def _tensorboard(out: Path, episode: int) -> Any:
    """A TensorBoard writer in ``out/tensorboard``; events past ``episode`` (written after
    the checkpoint a resumed run starts from) are dropped."""
    from torch.utils.tensorboard import SummaryWriter

    return SummaryWriter(log_dir=str(out / "tensorboard"), purge_step=episode or None)


def tensorboard_missing() -> str | None:
    """Why ``--tensorboard`` cannot work here, or ``None``."""
    return extra_missing("--tensorboard", "tensorboard", "tensorboard")


# ====================================================================== evaluation


class LearnedPolicy:
    """A run's application model acting greedily (``basic``: among allowed actions,
    unless trained without a mask). A reward-machine policy acts on the continuing
    (adjusted) wrapper whichever mode trained it: in use the cell goes on after an error.

    The livelock guard (runs whose training had one, ``livelock_actions`` > 0, unless
    ``guard=False``): after that many actions without a delivery or a change of the
    grippers' contents, the greedy rule acts until one happens. ``guarded`` and
    ``acted`` count the actions it took and all actions, for the report."""

    name = "agent"

    def __init__(self, out: Path, guard: bool = True) -> None:
        settings = RunSettings.read(out)
        self.approach = settings.approach
        self.learner = settings.learner
        self.cell = settings.cell_config()
        self.eval_approach = "basic" if self.approach == "basic" else "adjusted"
        self.machine_input = settings.dqn.machine_input
        self.deadlock_guard = settings.deadlock_guard
        self.load_order = settings.load_order
        self.guard_after = settings.dqn.livelock_actions if guard else 0
        self.guarded = self.acted = 0
        self._progress: tuple[int, tuple[int, ...]] | None = None
        self._still = 0
        env = self.make_env(self.cell)
        assert isinstance(env.observation_space, gym.spaces.Box)
        self.masked = False
        self.forward: Callable[[Any], NDArray[Any]]
        self.forward, self.masked = load_application(self.learner, out, settings, env)

    def make_env(self, config: CellConfig) -> gym.Env[Any, int]:
        return make_env(
            self.eval_approach,
            None,
            config,
            self.machine_input,
            self.deadlock_guard,
            self.load_order,
        )

    def start(self) -> None:
        self._progress, self._still = None, 0

    def act(self, env: gym.Env[Any, int], obs: Any, info: dict[str, Any]) -> int:
        self.acted += 1
        if self.guard_after:
            cell = cell_of(env)
            progress = (cell.delivered, tuple(cell.grippers))
            if progress != self._progress:
                self._progress, self._still = progress, 0
            else:
                self._still += 1
            if self._still >= self.guard_after:
                self.guarded += 1
                return greedy_guide(env, info)
        q = self.forward(obs)
        if self.masked:
            q = np.where(np.asarray(info["action_mask"], bool), q, -np.inf)
        return int(np.argmax(q))


#: The run's model without its livelock guard, evaluated beside the guarded agent.
UNGUARDED = "agent, unguarded"
#: The baselines every evaluation plays on the same episodes as the agent, where the cell
#: has them (:data:`gantry.sim.policies.BASELINES`, those marked ``evaluated``).
BASELINES = tuple(name for name, spec in POLICY_SPECS.items() if spec.evaluated)


def baselines_for(cell: CellConfig) -> tuple[str, ...]:
    """The baselines that exist for ``cell``."""
    return evaluated_baselines(cell)


def evaluate(
    out: Path,
    episodes: int = 100,
    long_hours: float = 10.0,
    agent: LearnedPolicy | None = None,
    show_progress: bool = False,
    full_information: bool = False,
) -> dict[str, Any]:
    """The agent (default: the run's, loaded from ``out``) and the baselines on the same
    validation episodes and long runs (with a progress bar on a terminal if asked);
    ``full_information``: the full-information optimum's policy beside them (it sees the
    hidden state) and its gain among the bounds."""
    agent = agent or LearnedPolicy(out)
    cell = agent.cell
    policies: dict[str, EvalPolicy] = {"agent": agent}
    if agent.guard_after:  # the model on its own, beside the guarded one
        policies[UNGUARDED] = LearnedPolicy(out, guard=False)
    policies.update({name: Baseline(name, cell) for name in baselines_for(cell)})
    if full_information:
        policies["full-information"] = Baseline("full-information", cell)
    # simulated hours: the validation episodes, the two long runs, the cycle, the scenarios
    total = len(policies) * (episodes / 3 + 2 * long_hours) + 3 + 3
    progress = Progress(
        total, unit="h", description=f"evaluating {out.name}", every=int(show_progress)
    )
    results: dict[str, Any] = {
        "approach": agent.approach,
        "learner": agent.learner,
        "cell": cell.name,
        "baselines": [name for name in policies if name not in ("agent", UNGUARDED)],
    }
    seeds = episode_seeds("validation", episodes)
    config = cell
    agent.acted = agent.guarded = 0
    validation: dict[str, list[EpisodeResult]] = {}
    for name, policy in policies.items():
        env = policy.make_env(config)
        validation[name] = []
        for seed in seeds:
            validation[name].append(play(policy, config, seed, env))
            progress.update(1 / 3)
    results["episodes"] = {name: summary(r) for name, r in validation.items()}
    results["bound"] = bounds_of(cell, "optimal-cycle" in policies, full_information)
    results["bound"]["shares"] = {
        name: e["throughput_mean"] / results["bound"]["best"]
        for name, e in results["episodes"].items()
    }
    against = paired_baselines(policies)
    paired_all = compare(validation, against=against)
    results["paired"] = paired_all["agent"]
    if UNGUARDED in policies:
        results["livelock_guard"] = {
            "after_actions": agent.guard_after,
            "validation_actions": agent.acted,
            "validation_guarded": agent.guarded,
            "unguarded_paired": paired_all[UNGUARDED],
        }
    results["long_run"] = _long_runs(policies, agent, long_hours, progress, results)
    results["cycle"] = _steady_cycle(agent)
    progress.update(3)
    results["scenarios"] = _scenarios(agent, progress)
    progress.close()
    return results


def _long_runs(
    policies: dict[str, EvalPolicy],
    agent: LearnedPolicy,
    hours: float,
    progress: Progress,
    results: dict[str, Any],
) -> dict[str, Any]:
    """One long run with failures and one without, every policy on the same one (the
    livelock guard's counts go into ``results``)."""
    runs: dict[str, Any] = {}
    cell = agent.cell
    for label, failures, index in (("failures", True, 0), ("no failures", False, 1)):
        long = dataclasses.replace(cell, episode_length=hours * 3600.0, failures=failures)
        seed = episode_seed("long-run", index)
        row: dict[str, Any] = {"hours": hours, "seed": seed}
        agent.acted = agent.guarded = 0
        for name, policy in policies.items():
            env = policy.make_env(long)
            r = play(policy, long, seed, env)
            progress.update(hours)
            row[name] = {"throughput": r.throughput, "errors": r.errors}
            if name == "agent" and isinstance(env, RewardMachineEnv):
                meets, inf = env.meets_muller_condition()
                row["meets_muller"] = meets
                row["inf_set_of_tail"] = sorted(inf)
        if "livelock_guard" in results:
            results["livelock_guard"][f"long_run_{label}"] = {
                "actions": agent.acted,
                "guarded": agent.guarded,
            }
        runs[label] = row
    return runs


def _steady_cycle(agent: LearnedPolicy) -> dict[str, Any]:
    """The policy's cycle without failures, parts always waiting."""
    steady = dataclasses.replace(
        agent.cell,
        failures=False,
        arrival=Distribution.uniform(0.0, 4.0),
        episode_length=3 * 3600.0,
    )
    env = agent.make_env(steady)
    run = play(agent, steady, episode_seed("long-run", 2), env, keep_actions=True)
    trace = list(env.trace[1:]) if isinstance(env, RewardMachineEnv) else []
    cycle = _cycle_lengths(env, list(run.actions_taken), trace)
    cycle["throughput"] = run.throughput
    return cycle


def _scenarios(agent: LearnedPolicy, progress: Progress) -> dict[str, Any]:
    """What the policy does when one station, the other or both fail."""
    names = agent.cell.layout.station_names
    scenarios: list[tuple[str, tuple[int, ...]]] = [(f"{names[0]} fails", (0,))]
    if len(names) > 1:
        scenarios += [(f"{names[1]} fails", (1,)), ("both fail", (0, 1))]
    found = {}
    for name, stations in scenarios:
        found[name] = _scenario(agent, stations)
        progress.update(1)
    return found


def bounds_of(cell: CellConfig, exact: bool, full_information: bool = False) -> dict[str, Any]:
    """The cell's bounds for evaluation.json: the capacity bound with and without its
    failures, the exact bound without failures where ``exact`` (it is cached by the
    optimal-cycle baseline), the full-information optimum where ``full_information``
    (cached by its baseline), and the best (least) for the cell as it runs."""
    from gantry.sim.bound import capacity_bound, relaxed_bound

    found: dict[str, Any] = {}
    for key, failures in (("capacity", cell.failures), ("capacity_without_failures", False)):
        b = capacity_bound(cell, failures)
        found[key] = {"parts_per_hour": b.parts_per_hour, "binding": b.binding}
    best = found["capacity"]["parts_per_hour"]
    if exact:
        # failures only take work away (a station down, its part lost): it bounds them too
        found["exact_without_failures"] = relaxed_bound(cell).parts_per_hour
        best = min(best, found["exact_without_failures"])
    if full_information:
        from gantry.sim.optimum import full_information_optimum

        found["full_information"] = full_information_optimum(cell).upper
        best = min(best, found["full_information"])
    found["best"] = best
    return found


def _cycle_lengths(env: gym.Env[Any, int], actions: list[int], trace: list[str]) -> dict[str, Any]:
    """The period of the steady tail's actions and of its machine states, and (the
    thesis's "twelve actions in the reward machine") how many actions pass between
    re-entries into one machine state within a period."""
    tail = actions[len(actions) // 2 :]
    env_cycle = _period(tail)
    machine_tail = trace[len(trace) // 2 :]
    machine_cycle = _period(machine_tail) if trace else None
    cycle: dict[str, Any] = {"environment_actions": env_cycle, "machine_actions": machine_cycle}
    if env_cycle is not None:
        names = env.unwrapped.action_labels  # type: ignore[attr-defined]
        cycle["actions"] = [names[a] for a in tail[:env_cycle]]
    if machine_cycle is not None:
        assert isinstance(env, RewardMachineEnv)
        cycle.update(_returns(machine_tail, machine_cycle, env.machine.initial))
    return cycle


def _returns(trace: Sequence[str], period: int, preferred: str) -> dict[str, Any]:
    """Actions between successive entries into ``preferred`` (else the period's first
    state) over one period; a self-loop is not an entry."""
    window = list(trace[: 2 * period + 1])
    state = preferred if preferred in window[:period] else window[0]
    entries = [i for i in range(1, len(window)) if window[i] == state != window[i - 1]]
    gaps = [b - a for a, b in itertools.pairwise(entries)]
    total, returns = 0, []
    for gap in gaps:  # one period's worth of returns
        if total >= period:
            break
        returns.append(gap)
        total += gap
    return {"return_state": state, "returns": returns}


def _period(sequence: Sequence[object]) -> int | None:
    n = len(sequence)
    for p in range(1, n // 3 + 1):
        if all(sequence[i] == sequence[i + p] for i in range(n - p)):
            return p
    return None


def _scenario(agent: LearnedPolicy, stations: tuple[int, ...]) -> str:
    """Fail the given stations after a warm-up and report the policy's next actions."""
    env = agent.make_env(dataclasses.replace(agent.cell, failures=False))
    obs, info = env.reset(seed=episode_seed("long-run", 3))
    for _ in range(60):
        obs, _, _, _, info = env.step(agent.act(env, obs, info))
    cell: GantryCell = env.unwrapped.cell  # type: ignore[attr-defined]
    for i in stations:
        cell.fail_station(i, repair_after=60.0)
    obs = _refresh(env)
    info = {"action_mask": env.unwrapped.action_masks()}  # type: ignore[attr-defined]
    names = env.unwrapped.action_labels  # type: ignore[attr-defined]
    taken, delivered_before = [], cell.delivered
    for _ in range(12):
        action = agent.act(env, obs, info)
        obs, _, _, _, info = env.step(action)
        taken.append(names[action] + (" (error)" if info.get("error") else ""))
    return (
        f"next actions: {', '.join(taken)}; delivered {cell.delivered - delivered_before} meanwhile"
    )


def _refresh(env: gym.Env[Any, int]) -> np.ndarray[Any, Any]:
    """The observation after the scenario changed the cell behind the environment's back."""
    base = env.unwrapped
    assert isinstance(base, GantryEnv)
    fresh = base.encode(base.cell.state())
    if isinstance(env, RewardMachineEnv):
        return env.observation_of(fresh, env.u)
    return fresh


def eval_main(argv: Sequence[str] | None = None) -> int:
    parser = eval_parser()
    args = parser.parse_args(argv)
    if args.episodes < 2:
        parser.error(
            f"--episodes must be at least 2 (a paired standard error), not {args.episodes}"
        )
    if not (0 < args.hours < float("inf")):
        parser.error(f"--hours must be a positive number, not {args.hours}")
    out = Path(args.dir)
    model = LEARNERS[_learner(out)].model_file
    if not (out / model).exists():
        print(f"error: {out}: no {model} (train with gantry-train first)", file=sys.stderr)
        return 2
    try:
        agent = LearnedPolicy(out)
    except UNREADABLE as error:
        print(f"error: {out}: cannot load the trained run: {error}", file=sys.stderr)
        return 2
    if args.full_information:
        from gantry.sim.bound import BoundUnavailable
        from gantry.sim.optimum import full_information_optimum, report_to_stderr

        try:
            full_information_optimum(agent.cell, report=report_to_stderr)
        except BoundUnavailable as error:
            print(f"error: --full-information: {error}", file=sys.stderr)
            return 2
    results = evaluate(
        out,
        args.episodes,
        args.hours,
        agent,
        show_progress=True,
        full_information=args.full_information,
    )
    with contextlib.suppress(OSError, ValueError):
        results["selection"] = json.loads((out / "selection.json").read_text())
    (out / "evaluation.json").write_text(json.dumps(results, indent=2))
    print(report_text(out, results))
    return 0


def _paired_text(p: dict[str, Any]) -> str:
    """A paired difference as gantry-eval prints it."""
    return (
        f"{p['mean_difference']:+.2f} parts/h (standard error {p['standard_error']:.2f}; "
        f"wins/ties/losses {p['wins']}/{p['ties']}/{p['losses']})"
    )


def _share(part: int, whole: int) -> str:
    return f"{part:,} ({100 * part / max(whole, 1):.1f} %)"


def _learner(out: Path) -> str:
    try:
        return RunSettings.read(out).learner
    except SpecError:
        return "dqn"


def report_text(out: Path, results: dict[str, Any]) -> str:
    """What gantry-eval prints."""
    cell = results.get("cell", "thesis")
    lines = [f"{out}: {results['approach']} ({results['learner']}) on the {cell} cell"]
    n = results["episodes"]["agent"]["n"]
    lines.append(f"  {n} twenty-minute validation episodes, the same for every policy:")
    for name, e in results["episodes"].items():
        lines.append(
            f"    {name:16s} {e['throughput_mean']:7.2f} parts/h (sd {e['throughput_sd']:.2f}), "
            f"{e['errors_mean']:.2f} errors per episode"
        )
    for against, p in results["paired"].items():
        lines.append(f"  agent - {against:14s} {_paired_text(p)}")
    if "bound" in results:
        b = results["bound"]
        exact = b.get("exact_without_failures")
        what = f"capacity bound {b['capacity']['parts_per_hour']:.2f} ({b['capacity']['binding']})"
        if exact is not None:
            what += f", exact bound without failures {exact:.2f}"
        if "full_information" in b:
            what += f", full-information optimum {b['full_information']:.2f}"
        shares = ", ".join(f"{name} {100 * v:.1f} %" for name, v in b["shares"].items())
        lines.append(f"  best bound {b['best']:.2f} parts/h ({what}); share of it: {shares}")
    guard = results.get("livelock_guard")
    if guard is not None:
        lines.append(
            f"  livelock guard (the greedy rule acts after {guard['after_actions']} actions "
            "without a delivery or a change of the grippers): "
            f"{_share(guard['validation_guarded'], guard['validation_actions'])} of the "
            "validation actions"
        )
        for against, p in guard["unguarded_paired"].items():
            lines.append(f"  without it: agent - {against} {_paired_text(p)}")
    for label, row in results["long_run"].items():
        shown = ("agent", *((UNGUARDED,) if UNGUARDED in row else ()))
        shown += tuple(results.get("baselines", BASELINES))
        parts = ", ".join(f"{name} {row[name]['throughput']:.2f}" for name in shown)
        lines.append(
            f"  {row['hours']:g} h run, {label}: {parts} parts/h "
            f"(agent errors {row['agent']['errors']})"
        )
        if guard is not None and f"long_run_{label}" in guard:
            g = guard[f"long_run_{label}"]
            lines.append(f"    livelock guard: {_share(g['guarded'], g['actions'])} of the actions")
        if "meets_muller" in row:
            tail = ", ".join(row["inf_set_of_tail"])
            lines.append(f"    trace meets 𝓕: {row['meets_muller']} (inf-set of the tail: {tail})")
    c = results["cycle"]
    env_len, machine_len = c["environment_actions"], c["machine_actions"]
    lines.append(
        f"  cycle without failures, parts always waiting: {env_len} environment actions, "
        f"{machine_len} machine actions, {c['throughput']:.2f} parts/h"
    )
    if c.get("actions"):
        lines.append(f"    {'; '.join(c['actions'])}")
    if c.get("returns"):
        lines.append(f"  re-entries into {c['return_state']} after {c['returns']} actions")
    for name, text in results["scenarios"].items():
        lines.append(f"  {name}: {text}")
    if (verdict := selection_text(results.get("selection", {}))) is not None:
        lines.append(f"  model selection: {verdict}")
    return "\n".join(lines)


__all__ = ["APPROACHES", "eval_main", "train_main"]
