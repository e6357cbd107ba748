"""Multi-objective search for Pareto-optimal gains: a fraction of a grid's simulations.

``search(evaluate, SearchSettings(bounds, budget, seed))`` asks a sampler (Optuna's
multivariate TPE by default, :mod:`slipmj.search.samplers`) for batches of gain pairs in
a continuous box, evaluates each batch in one call (:func:`simulator` wraps
:func:`slipmj.simulate`), and stores its state after each batch so that an interrupted
search resumes with the same result (:mod:`slipmj.search.engine`).
"""

from slipmj.search.engine import (
    DEFAULT_BATCH_SIZE,
    SearchResult,
    SearchSettings,
    search,
    state_file,
)
from slipmj.search.samplers import SAMPLERS, Bounds

__all__ = [
    "DEFAULT_BATCH_SIZE",
    "SAMPLERS",
    "Bounds",
    "SearchResult",
    "SearchSettings",
    "search",
    "state_file",
]
