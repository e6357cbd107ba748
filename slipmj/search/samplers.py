"""Where the search's next gain pairs come from: one table of samplers, one protocol.

A sampler proposes a batch of gain pairs (:meth:`Sampler.ask`), then learns their
objectives (:meth:`Sampler.tell`), batch after batch. Given its seed and the same
objectives told in the same order, it proposes the same gains bit for bit: that is what
lets :mod:`slipmj.search.engine` rebuild it on resume by replaying the stored batches.

- ``tpe-fill`` (:data:`KEPT`): ``tpe``, with every 2nd batch from batch 7 (from 0) asked of
  :mod:`slipmj.search.fill`: pairs in the largest gaps of the front found so far, around
  its points and on the box's edge near them. On the paper's problem, at 900
  evaluations, it reaches epsilon <= 1.01 at seeds 0-9 on 10 of 10 for PI and 8 of 10
  for MPI, none past 1.013 (``tpe``: 8 and 3 of 10; NSGA-II: none), at seeds 10-19 on
  9 and 7 of 10, up to 1.016: docs/search.md, ``slipmj bench --only search``.
- ``tpe``: Optuna's multivariate TPE, a batch asked at once with the constant liar (the
  pairs still running count as bad, so a batch spreads out).
- ``random``: uniform in the bounds (numpy), the baseline every search must beat.
- ``nsga2``: Optuna's NSGA-II, one generation per batch.
- ``pymoo-nsga2``: pymoo's NSGA-II (measured against TPE; pymoo is not a dependency).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from slipmj.core.choices import KEPT_SAMPLER
from slipmj.errors import InputError, UnavailableError


@dataclass(frozen=True)
class Bounds:
    """The continuous box searched: K_P in [kp_min, kp_max] N s/m, K_I in [ki_min,
    ki_max] N/m (a sweep's grid ranges, without their step)."""

    kp_min: float
    kp_max: float
    ki_min: float
    ki_max: float

    def __post_init__(self):
        for name, lo, hi in (("kp", self.kp_min, self.kp_max), ("ki", self.ki_min, self.ki_max)):
            if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo < hi):
                raise InputError(f"bounds.{name}: expected 0 <= min < max, got [{lo}, {hi}]")

    def to_dict(self) -> dict:
        return {"kp": [self.kp_min, self.kp_max], "ki": [self.ki_min, self.ki_max]}


class Sampler(Protocol):
    """Proposes gain pairs in batches; deterministic given its seed and what it is told."""

    def ask(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``n`` gain pairs to evaluate next: K_P and K_I, each ``(n,)``."""
        ...

    def tell(self, mnf: np.ndarray, tsd: np.ndarray) -> None:
        """The objectives of the last batch asked, each ``(n,)``; NaN where a run failed."""
        ...


class RandomSampler:
    """Independent uniform draws in the bounds (the baseline)."""

    def __init__(self, bounds: Bounds, seed: int):
        self._bounds = bounds
        self._rng = np.random.default_rng(seed)

    def ask(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        b = self._bounds
        u = self._rng.random((n, 2))  # both columns from one draw: one stream
        return (
            b.kp_min + u[:, 0] * (b.kp_max - b.kp_min),
            b.ki_min + u[:, 1] * (b.ki_max - b.ki_min),
        )

    def tell(self, mnf, tsd) -> None:
        pass


class OptunaSampler:
    """An Optuna sampler driven by ask and tell on an in-memory study.

    Non-finite objectives (a diverged run) are told as a failed trial, which Optuna's
    samplers leave out of their model, instead of a made-up large value.
    """

    def __init__(self, bounds: Bounds, seed: int, which: str, batch_size: int):
        try:
            import optuna
        except ImportError:
            raise UnavailableError(
                f"the {which} sampler needs Optuna (pip install 'slipmj[search]')"
            ) from None

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        with warnings.catch_warnings():  # multivariate TPE is still flagged experimental
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            sampler: optuna.samplers.BaseSampler
            if which == "tpe":
                sampler = optuna.samplers.TPESampler(
                    multivariate=True, constant_liar=True, seed=seed
                )
            else:
                sampler = optuna.samplers.NSGAIISampler(population_size=batch_size, seed=seed)
        self._study = optuna.create_study(directions=["minimize", "minimize"], sampler=sampler)
        self._space: dict[str, optuna.distributions.BaseDistribution] = {
            "kp": optuna.distributions.FloatDistribution(bounds.kp_min, bounds.kp_max),
            "ki": optuna.distributions.FloatDistribution(bounds.ki_min, bounds.ki_max),
        }
        self._asked: list = []
        self._fail = optuna.trial.TrialState.FAIL

    def ask(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        import optuna

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            self._asked = [self._study.ask(self._space) for _ in range(n)]
        return (
            np.array([t.params["kp"] for t in self._asked]),
            np.array([t.params["ki"] for t in self._asked]),
        )

    def tell(self, mnf, tsd) -> None:
        for trial, m, s in zip(self._asked, mnf, tsd):
            if np.isfinite(m) and np.isfinite(s):
                self._study.tell(trial, [float(m), float(s)])
            else:
                self._study.tell(trial, state=self._fail)
        self._asked = []


class FrontFillSampler:
    """Multivariate TPE (:class:`OptunaSampler`), with every ``every``-th batch from batch
    ``warmup`` on asked of :func:`slipmj.search.fill.propose` instead: gain pairs in the
    largest gaps of the front found so far (in the worst-case epsilon between
    neighbours), around its points and its two ends. TPE is told those pairs too
    (enqueued as its own trials), so both learn from every evaluation.

    Why: TPE models where good pairs are, not where the found front is thin; at 900
    evaluations its MPI front kept gaps of 1-2 % (epsilon 1.010-1.012 at seeds 0 and 2)
    that TPE fills only by 1,300. TPE's own batches are what bring PI's front forward,
    so they alternate with the filling. The schedule counts batches, not the budget, so
    a larger budget still asks a smaller one's batches first (the state is reused).
    """

    def __init__(self, bounds: Bounds, seed: int, batch_size: int, warmup: int, every: int):
        import optuna

        self._tpe = OptunaSampler(bounds, seed, "tpe", batch_size)
        self._bounds = bounds
        # Its own stream, apart from TPE's: the fill's draws never shift TPE's.
        self._rng = np.random.default_rng([seed, 1])
        self._warmup, self._every = warmup, every
        self._batch = 0  # batches asked so far
        self._told: list[np.ndarray] = []  # rows kp, ki, mnf, tsd of every pair told
        self._asked: tuple[np.ndarray, np.ndarray] | None = None
        self._optuna = optuna

    def fills(self, batch: int) -> bool:
        """True if batch number ``batch`` (from 0) is asked of the gap filling."""
        return batch >= self._warmup and (batch - self._warmup) % self._every == 0

    def ask(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        if not (self.fills(self._batch) and self._told):
            kp, ki = self._tpe.ask(n)
        else:
            from slipmj.search import fill

            told = np.vstack(self._told)
            kp, ki = fill.propose(
                told[:, 0], told[:, 1], told[:, 2], told[:, 3], n, self._bounds, self._rng
            )
            tpe = self._tpe
            with warnings.catch_warnings():  # enqueue_trial is flagged experimental
                warnings.simplefilter("ignore", self._optuna.exceptions.ExperimentalWarning)
                for p, i in zip(kp, ki):
                    tpe._study.enqueue_trial({"kp": float(p), "ki": float(i)})
                tpe._asked = [tpe._study.ask(tpe._space) for _ in range(n)]
            # What Optuna stored is what is evaluated (a float round trip, checked).
            got = np.array([[t.params["kp"], t.params["ki"]] for t in tpe._asked])
            kp, ki = got[:, 0], got[:, 1]
        self._batch += 1
        self._asked = (kp, ki)
        return kp, ki

    def tell(self, mnf, tsd) -> None:
        assert self._asked is not None, "tell before ask"
        kp, ki = self._asked
        self._told.append(np.column_stack([kp, ki, mnf, tsd]).astype(float))
        self._tpe.tell(mnf, tsd)
        self._asked = None


#: The kept sampler's gap-filling schedule: TPE alone for its first 7 batches (350
#: evaluations at 50 a batch, a front to fill), then every 2nd batch fills gaps (7, 9,
#: ..., 17: 6 of the 18 batches of 900 evaluations, the last one among them). Every
#: batch filling from the 7th leaves PI's front behind (TPE's batches are what bring
#: it forward), every 4th from the 8th leaves MPI's gaps open (docs/search.md).
FILL_WARMUP_BATCHES = 7
FILL_EVERY_BATCHES = 2


class PymooNSGA2:
    """pymoo's NSGA-II through its ask-and-tell interface, one generation per batch
    (the batch size is its population). For the library comparison only."""

    def __init__(self, bounds: Bounds, seed: int, batch_size: int):
        try:
            from pymoo.algorithms.moo.nsga2 import NSGA2
            from pymoo.core.problem import Problem
        except ImportError:
            raise UnavailableError(
                "the pymoo-nsga2 sampler needs pymoo (pip install pymoo)"
            ) from None
        problem = Problem(
            n_var=2,
            n_obj=2,
            xl=np.array([bounds.kp_min, bounds.ki_min]),
            xu=np.array([bounds.kp_max, bounds.ki_max]),
        )
        self._problem = problem
        self._algorithm = NSGA2(pop_size=batch_size)
        self._algorithm.setup(problem, seed=seed, termination=("n_gen", 10**9))
        self._pop = None

    def ask(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        pop = self._algorithm.ask()
        x = pop.get("X")
        if x.shape[0] != n:
            raise InputError(f"pymoo-nsga2: asks whole generations of {x.shape[0]}, not {n}")
        self._pop = pop
        return x[:, 0].copy(), x[:, 1].copy()

    def tell(self, mnf, tsd) -> None:
        from pymoo.core.evaluator import Evaluator
        from pymoo.problems.static import StaticProblem

        f = np.column_stack([mnf, tsd]).astype(float)
        f[~np.isfinite(f)] = np.finfo(float).max  # pymoo has no failed state
        Evaluator().eval(StaticProblem(self._problem, F=f), self._pop)
        self._algorithm.tell(infills=self._pop)


#: The sampler slipmj keeps (a search's default; ``sweep.method: search`` runs it).
KEPT = KEPT_SAMPLER

#: Every sampler by name: ``make(bounds, seed, batch_size)``.
SAMPLERS: dict[str, Callable[[Bounds, int, int], Sampler]] = {
    "tpe-fill": lambda b, seed, batch: FrontFillSampler(
        b, seed, batch, FILL_WARMUP_BATCHES, FILL_EVERY_BATCHES
    ),
    "tpe": lambda b, seed, batch: OptunaSampler(b, seed, "tpe", batch),
    "random": lambda b, seed, batch: RandomSampler(b, seed),
    "nsga2": lambda b, seed, batch: OptunaSampler(b, seed, "nsga2", batch),
    "pymoo-nsga2": lambda b, seed, batch: PymooNSGA2(b, seed, batch),
}


def make_sampler(name: str, bounds: Bounds, seed: int, batch_size: int) -> Sampler:
    """The sampler ``name`` (a key of :data:`SAMPLERS`), seeded."""
    if name not in SAMPLERS:
        raise InputError(f"sampler: expected one of {', '.join(SAMPLERS)}, got {name!r}")
    return SAMPLERS[name](bounds, seed, batch_size)
