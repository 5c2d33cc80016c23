"""Measuring order: a short open path through the chosen poses, and approach poses against backlash.

Travel is the sum over consecutive poses of the joint distance: L1 (total joint motion, rad or m)
by default, or the largest single joint move ("max", proportional to the time of a synchronised
move at equal joint speeds). The path is the best nearest-neighbour tour over every start pose,
improved by 2-opt segment reversals and Or-opt moves of one pose until neither finds a gain.
"""

from __future__ import annotations

import numpy as np

from .errors import CalibError

METRICS = ("l1", "max")


def distances(Q: np.ndarray, metric: str = "l1") -> np.ndarray:
    """(N, N) joint distances between configurations."""
    if metric not in METRICS:
        raise CalibError(f"unknown travel metric '{metric}'; use l1 or max", None, "--travel-metric")
    diff = np.abs(Q[:, None, :] - Q[None, :, :])
    return diff.sum(-1) if metric == "l1" else diff.max(-1)


def path_length(order: np.ndarray, D: np.ndarray) -> float:
    """Length of the open path visiting `order`."""
    order = np.asarray(order)
    return float(D[order[:-1], order[1:]].sum()) if len(order) > 1 else 0.0


def nearest_neighbour(D: np.ndarray, start: int) -> np.ndarray:
    """Greedy open path from `start`, always to the closest unvisited pose."""
    n = len(D)
    seen = np.zeros(n, dtype=bool)
    order = [start]
    seen[start] = True
    for _ in range(n - 1):
        d = np.where(seen, np.inf, D[order[-1]])
        nxt = int(np.argmin(d))
        order.append(nxt)
        seen[nxt] = True
    return np.array(order)


def two_opt(order: np.ndarray, D: np.ndarray, free_start: bool = True) -> np.ndarray:
    """Reverse segments order[i+1..j] while that shortens the open path (best move per i).

    With free_start, prefixes order[0..j] may be reversed too (the path's first pose changes).
    """
    order = order.copy()
    n = len(order)
    improved = True
    while improved:
        improved = False
        if free_start:  # reverse order[0..j]: edge (o[j], o[j+1]) becomes (o[0], o[j+1])
            js = np.arange(1, n - 1)
            gain = D[order[js], order[js + 1]] - D[order[0], order[js + 1]]
            j = int(np.argmax(gain)) if len(js) else 0
            if len(js) and gain[j] > 1e-12:
                order[: js[j] + 1] = order[: js[j] + 1][::-1]
                improved = True
        for i in range(n - 2):
            a, b = order[i], order[i + 1]
            js = np.arange(i + 2, n)  # reverse order[i+1..j]
            c = order[js]
            has_next = js + 1 < n
            nxt = order[np.minimum(js + 1, n - 1)]
            old = D[a, b] + np.where(has_next, D[c, nxt], 0.0)
            new = D[a, c] + np.where(has_next, D[b, nxt], 0.0)
            gain = old - new
            j = int(np.argmax(gain))
            if gain[j] > 1e-12:
                jj = js[j]
                order[i + 1: jj + 1] = order[i + 1: jj + 1][::-1]
                improved = True
    return order


def or_opt(order: np.ndarray, D: np.ndarray, free_start: bool = True) -> np.ndarray:
    """Move single poses to where they lengthen the path least, while that shortens it."""
    order = list(order)
    first = 0 if free_start else 1
    improved = True
    while improved:
        improved = False
        for k in range(first, len(order)):
            x = order[k]
            prev = order[k - 1] if k > 0 else None
            nxt = order[k + 1] if k + 1 < len(order) else None
            removed = (D[prev, x] if prev is not None else 0.0) + (D[x, nxt] if nxt is not None else 0.0) \
                - (D[prev, nxt] if prev is not None and nxt is not None else 0.0)
            rest = order[:k] + order[k + 1:]
            r = np.array(rest)
            inner = D[r[:-1], x] + D[x, r[1:]] - D[r[:-1], r[1:]]  # between rest[i] and rest[i+1]
            cand = np.concatenate([[D[x, r[0]] if free_start else np.inf], inner, [D[r[-1], x]]])
            pos = int(np.argmin(cand))
            if cand[pos] < removed - 1e-12:
                order = rest[:pos] + [x] + rest[pos:]
                improved = True
                break
    return np.array(order)


def order_poses(Q: np.ndarray, metric: str = "l1", start: np.ndarray | None = None,
                avoid: set[tuple[int, int]] | None = None) -> np.ndarray:
    """A short open path through the configurations Q (N, n): indices in measuring order.

    With `start` (a configuration, e.g. the robot's current one) the path begins at the pose
    closest to it; otherwise at whichever pose gives the shortest path. Moves between the pairs
    in `avoid` (indices into Q) are made so long that the path takes them only if it must.
    """
    n = len(Q)
    if n <= 2:
        return np.arange(n)
    D = distances(Q, metric)
    if avoid:
        big = 1e3 * (float(D.max()) + 1.0)
        for a, b in avoid:
            D[a, b] += big
            D[b, a] += big
    free = start is None
    if free:
        starts = range(n)
    else:
        starts = [int(np.argmin(distances(np.vstack([start, Q]), metric)[0, 1:]))]
    best = min((nearest_neighbour(D, s) for s in starts), key=lambda o: path_length(o, D))
    best_len = path_length(best, D)
    for _ in range(50):
        o = or_opt(two_opt(best, D, free), D, free)
        length = path_length(o, D)
        if length >= best_len - 1e-12:
            break
        best, best_len = o, length
    return best


def travel(Q: np.ndarray, metric: str = "l1") -> float:
    """Joint travel of visiting Q's rows in order."""
    if len(Q) < 2:
        return 0.0
    diff = np.abs(np.diff(Q, axis=0))
    return float((diff.sum(-1) if metric == "l1" else diff.max(-1)).sum())


def approach_poses(Q: np.ndarray, lower: np.ndarray, upper: np.ndarray, step: float,
                   direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each pose q, the pose q - direction * step from which every joint moves in `direction`.

    Returns (approach poses, (N, n) booleans: joint cannot approach from that side, being within
    `step` of its limit; such joints are clamped at the limit and arrive from the other side or not at all).
    """
    A = Q - direction * step
    clamped = (A < lower - 1e-12) | (A > upper + 1e-12)
    return np.clip(A, lower, upper), clamped
