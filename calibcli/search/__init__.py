"""Pose selection: pick `count` of the candidate poses maximising an observability criterion.

Every method implements `SearchMethod.select` (base); add one by subclassing and listing it in
METHODS. logdet holds the O1 engine (rank-k determinant updates and their bounds), exchange the
default greedy/Fedorov method, stochastic the random, annealing and genetic methods.
"""

from __future__ import annotations

import numpy as np

from ..errors import CalibError
from ..observability import Criterion, Design
from .base import SearchMethod, SearchResult
from .exchange import GreedyExchange
from .logdet import Candidates, LogDetState, greedy_logdet
from .stochastic import Genetic, RandomSearch, SimulatedAnnealing

__all__ = ["METHODS", "Candidates", "Genetic", "GreedyExchange", "LogDetState", "RandomSearch", "SearchMethod",
           "SearchResult", "SimulatedAnnealing", "greedy_logdet", "method", "random_baseline"]


METHODS: dict[str, type[SearchMethod]] = {m.name: m for m in (RandomSearch, GreedyExchange, SimulatedAnnealing, Genetic)}


def method(name: str) -> SearchMethod:
    """A search method by name."""
    if name not in METHODS:
        raise CalibError(f"unknown method '{name}'; use one of {', '.join(METHODS)}", None, "--method")
    return METHODS[name]()


def random_baseline(design: Design, count: int, crit: Criterion, seed: int, draws: int = 21) -> dict:
    """The criterion for random draws of the same size: median (reported), min and max."""
    rng = np.random.default_rng([seed, 7919])
    vals = [design.value(np.sort(rng.choice(design.n, size=count, replace=False)), crit) for _ in range(draws)]
    return {"value": float(np.median(vals)), "min": float(np.min(vals)), "max": float(np.max(vals)), "draws": draws}

