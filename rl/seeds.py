"""Disjoint seed streams for episodes: training, review (model selection), validation and
long runs never share an episode seed.

An episode seed is ``stream << 60 | h``, with ``h`` 60 bits that
``numpy.random.SeedSequence`` derives from (run seed, index): the top bits keep the
streams apart by construction; within a stream, seeds differ unless two 60-bit hashes
collide. Review, validation and long-run seeds do not depend on the run's seed, so that
every run and every baseline is judged on the very same episodes.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

Stream = Literal["training", "review", "validation", "long-run"]
STREAMS: tuple[Stream, ...] = ("training", "review", "validation", "long-run")
_BITS = 60


def episode_seed(stream: Stream, index: int, run_seed: int = 0) -> int:
    """The seed of episode ``index`` of ``stream``; ``run_seed`` matters for training
    only (every run plays the same review, validation and long-run episodes)."""
    if stream not in STREAMS:
        raise ValueError(f"unknown seed stream {stream!r}; choose from {', '.join(STREAMS)}")
    if index < 0 or run_seed < 0:
        raise ValueError(f"index and run seed must be non-negative, not {index}, {run_seed}")
    code = STREAMS.index(stream) + 1
    if stream != "training":
        run_seed = 0  # the same episodes for every run
    words = np.random.SeedSequence([code, run_seed, index]).generate_state(2, np.uint32)
    h = (int(words[0]) << 32 | int(words[1])) & ((1 << _BITS) - 1)
    return code << _BITS | h


def episode_seeds(stream: Stream, count: int, run_seed: int = 0, start: int = 0) -> list[int]:
    """Seeds of episodes ``start .. start + count - 1`` of ``stream``."""
    return [episode_seed(stream, start + i, run_seed) for i in range(count)]


def stream_of(seed: int) -> Stream:
    """Which stream an episode seed belongs to."""
    code = seed >> _BITS
    if not 1 <= code <= len(STREAMS):
        raise ValueError(f"seed {seed} belongs to no stream")
    return STREAMS[code - 1]


def review_seeds(n: int) -> list[int]:
    """The seeds of the ``n`` review episodes model selection plays (a stream of
    their own, disjoint from training, validation and long runs)."""
    return episode_seeds("review", n)


def attempt_seed(run_seed: int, attempt: int) -> int:
    """The seed of a learner's initial values on a run's ``attempt`` (0: the run seed
    itself; later ones, a restart's, a 32-bit seed of their own)."""
    if attempt == 0:
        return run_seed
    return int(np.random.SeedSequence([0, run_seed, attempt]).generate_state(1, np.uint32)[0])
