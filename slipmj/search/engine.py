"""The search loop: ask a batch, evaluate it in one batched call, tell, store, repeat.

Reproducible and resumable: the sampler is seeded, and after every batch the whole
list of evaluated batches is stored atomically (:mod:`slipmj.search.state`). On resume
a fresh sampler with the same seed is asked again batch by batch and told the stored
objectives instead of evaluating; each replayed batch must be asked with exactly the
stored gains (bit for bit), else it and every later one is evaluated again. So an
interrupted search ends with the same gains and results as one never interrupted, and
a stored state another version of the sampler would not reproduce is never trusted.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slipmj.errors import InputError
from slipmj.search import state as stored
from slipmj.search.samplers import KEPT, SAMPLERS, Bounds, make_sampler

#: Gain pairs asked at once: one batched simulation each (one MuJoCo batch), and the
#: measured sweet spot of TPE with the constant liar (FACTS: 50 at a time).
DEFAULT_BATCH_SIZE = 50

#: ``evaluate(kp, ki) -> {"mnf": (n,), "tsd": (n,), ...}``: metrics per gain pair, N and
#: m; other per-pair arrays (stop_time, diverged, ...) are kept alongside.
Evaluate = Callable[[np.ndarray, np.ndarray], Mapping]


@dataclass(frozen=True)
class SearchSettings:
    """What a search is: its box, its sampler, its seed, its budget and batch size."""

    bounds: Bounds
    budget: int  # evaluations (simulations) in all
    seed: int = 0
    batch_size: int = DEFAULT_BATCH_SIZE
    sampler: str = KEPT  # a key of slipmj.search.samplers.SAMPLERS

    def __post_init__(self):
        if not (isinstance(self.budget, int) and self.budget >= 1):
            raise InputError(f"budget: expected a whole number >= 1, got {self.budget!r}")
        if not (isinstance(self.batch_size, int) and self.batch_size >= 1):
            raise InputError(f"batch_size: expected a whole number >= 1, got {self.batch_size!r}")
        if not isinstance(self.seed, int):
            raise InputError(f"seed: expected a whole number, got {self.seed!r}")
        if self.sampler not in SAMPLERS:
            raise InputError(
                f"sampler: expected one of {', '.join(SAMPLERS)}, got {self.sampler!r}"
            )

    def batch_sizes(self) -> list[int]:
        """Pairs of each batch: ``batch_size`` each, the last one what is left."""
        full, rest = divmod(self.budget, self.batch_size)
        return [self.batch_size] * full + ([rest] if rest else [])

    def key(self, identity=None) -> str:
        """Names the stored state: everything but the budget (a larger budget reuses
        the batches of a smaller one, which the same seed asks first), and the problem
        ``identity`` (any JSON value: plant, controller, model...)."""
        ident = {
            "format": stored.STATE_FORMAT,
            "bounds": self.bounds.to_dict(),
            "seed": self.seed,
            "batch_size": self.batch_size,
            "sampler": self.sampler,
            "problem": identity,
        }
        return hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:20]


@dataclass(frozen=True)
class SearchResult:
    """Every pair evaluated, in the order asked: ``kp``, ``ki`` ``(n,)`` and ``arrays``
    (what ``evaluate`` returned, concatenated, ``(n,)`` each). ``batch`` gives each pair's
    batch number; ``reused`` batches came from the stored state, and ``rejected`` says
    why a stored state (or part of it) was not used."""

    settings: SearchSettings
    kp: np.ndarray
    ki: np.ndarray
    arrays: dict
    batch: np.ndarray
    reused: int
    evaluated: int
    rejected: str | None = None

    @property
    def n(self) -> int:
        return int(self.kp.shape[0])

    @property
    def objectives(self) -> np.ndarray:
        """(MNF, TSD) of every pair, ``(n, 2)``."""
        return np.column_stack([self.arrays["mnf"], self.arrays["tsd"]])


def _evaluated(evaluate: Evaluate, kp, ki) -> dict:
    out = {k: np.asarray(v) for k, v in dict(evaluate(kp, ki)).items()}
    for k in ("mnf", "tsd"):
        if k not in out:
            raise InputError(f"evaluate: returned no {k!r} (expected a mapping with mnf and tsd)")
    for k, v in out.items():
        if v.shape != kp.shape:
            raise InputError(f"evaluate: {k} has shape {v.shape}, expected {kp.shape}")
    out["mnf"], out["tsd"] = out["mnf"].astype(float), out["tsd"].astype(float)
    return out


def search(
    evaluate: Evaluate,
    settings: SearchSettings,
    *,
    state_path=None,
    identity=None,
    on_batch: Callable[[int, int], None] | None = None,
) -> SearchResult:
    """Runs the search ``settings`` describes, evaluating batches with ``evaluate``.

    Args:
      evaluate: ``evaluate(kp, ki)`` of ``(n,)`` gains (N s/m, N/m), returning a mapping
        with at least ``mnf`` (N) and ``tsd`` (m), ``(n,)`` each; NaN where a run failed.
      settings: the search.
      state_path: a file to store the state in after each batch, and resume from; None
        keeps nothing.
      identity: a JSON value naming the problem (changes the state's key).
      on_batch: optional ``on_batch(pairs_done, budget)`` after each batch.

    Raises:
      OutputError: the state cannot be written.
    """
    key = settings.key(identity)
    batches, why = stored.load(state_path, key) if state_path is not None else ([], None)
    sampler = make_sampler(settings.sampler, settings.bounds, settings.seed, settings.batch_size)
    done: list[stored.Batch] = []
    reused = 0
    rejected = why
    for size in settings.batch_sizes():
        kp, ki = sampler.ask(size)
        j = len(done)
        replay = batches[j] if j < len(batches) and rejected is None else None
        if replay is not None and not (
            np.array_equal(replay.kp, kp) and np.array_equal(replay.ki, ki)
        ):
            rejected = (
                f"batch {j} of the stored state is not what the sampler asks now; "
                f"batches {j} to {len(batches) - 1} evaluated again"
            )
            replay = None
        if replay is not None:
            batch = replay
            reused += 1
        else:
            batch = stored.Batch(kp, ki, _evaluated(evaluate, kp, ki))
        sampler.tell(batch.arrays["mnf"], batch.arrays["tsd"])
        done.append(batch)
        if replay is None and state_path is not None:
            # Never shorter than what is stored: a smaller budget keeps a larger one's work.
            keep = done + (batches[len(done) :] if rejected is None else [])
            stored.save(state_path, key, keep)
        if on_batch is not None:
            on_batch(sum(b.n for b in done), settings.budget)
    if rejected is not None:
        warnings.warn(f"{state_path}: {rejected}; computed again", stacklevel=2)
    names = list(done[0].arrays) if done else ["mnf", "tsd"]
    arrays = {k: np.concatenate([b.arrays[k] for b in done]) for k in names}
    return SearchResult(
        settings=settings,
        kp=np.concatenate([b.kp for b in done]),
        ki=np.concatenate([b.ki for b in done]),
        arrays=arrays,
        batch=np.concatenate([np.full(b.n, i) for i, b in enumerate(done)]),
        reused=reused,
        evaluated=len(done) - reused,
        rejected=rejected,
    )


def state_file(folder, settings: SearchSettings, identity=None) -> Path:
    """Where a run folder keeps a search's state: ``folder/search-<key>.json``."""
    return Path(folder) / f"search-{settings.key(identity)}.json"
