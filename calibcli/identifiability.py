"""The identifiable (minimal) parameter set: column-pivoted QR in a fixed priority order.

Columns are normalised, then taken in priority order (each parameter's rank class: base,
points (markers, a measurement kind's unknowns), placements base-to-tip, joint terms); a column is kept when what is left of it after projecting out
the kept ones exceeds `tol` (the largest possible pivot being 1). The order, not round-off,
decides between equivalent parameters, so the set is the same on every machine.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .kinematics import KinematicModel
from .parameters import Parameter

DEFAULT_TOL = 1e-6


@dataclass(frozen=True)
class Identifiability:
    """Result of the rank analysis over the candidate parameters."""

    kept: tuple[int, ...]  # parameter indices, ascending
    dropped: dict[int, list[tuple[int, float]]]  # index -> [(kept index absorbing it, coefficient)]
    pivots: dict[int, float]  # index -> relative residual norm when it was considered
    condition_number: float  # of the column-normalised identifiable Jacobian


def priority_order(params: Sequence[Parameter], candidates: list[int]) -> list[int]:
    """Candidates sorted by rank class (base, points, placements, joint terms), then layout order."""
    return sorted(candidates, key=lambda i: (params[i].rank, i))


def analyse(J: np.ndarray, params: Sequence[Parameter], candidates: list[int],
            tol: float = DEFAULT_TOL) -> Identifiability:
    """Rank analysis of the stacked Jacobian J (rows x len(params)) restricted to `candidates`."""
    A = J.reshape(-1, J.shape[-1])
    norms = np.linalg.norm(A, axis=0)
    basis: list[np.ndarray] = []
    kept: list[int] = []
    pivots: dict[int, float] = {}
    for i in priority_order(params, candidates):
        if norms[i] <= 1e-12:
            pivots[i] = 0.0
            continue
        r = A[:, i] / norms[i]
        for _ in range(2):  # re-orthogonalise once for stability
            for b in basis:
                r = r - (b @ r) * b
        pivot = float(np.linalg.norm(r))
        pivots[i] = pivot
        if pivot > tol:
            basis.append(r / pivot)
            kept.append(i)
    kept_sorted = sorted(kept)
    An = A[:, kept_sorted] / norms[kept_sorted]
    dropped: dict[int, list[tuple[int, float]]] = {}
    for i in candidates:
        if i in kept:
            continue
        if norms[i] <= 1e-12:
            dropped[i] = []
            continue
        coef, *_ = np.linalg.lstsq(An, A[:, i] / norms[i], rcond=None)
        order = np.argsort(-np.abs(coef))
        big = [(kept_sorted[k], float(coef[k])) for k in order[:3] if abs(coef[k]) >= 0.1 * abs(coef[order[0]])]
        dropped[i] = big
    s = np.linalg.svd(An, compute_uv=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    return Identifiability(tuple(kept_sorted), dropped, pivots, cond)


def random_configurations(model: KinematicModel, count: int, seed: int) -> np.ndarray:
    """Uniform draws inside the joint ranges (seeded, platform independent)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(model.lower, model.upper, size=(count, model.n_joints))
