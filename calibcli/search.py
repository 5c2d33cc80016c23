"""Pose selection: pick `count` of the candidate poses maximising an observability criterion.

Every method implements `SearchMethod.select`; add one by subclassing and listing it in METHODS.
For O1 the exchange method keeps A^-1 and every candidate's k x k block G = J_x A^-1 J_x^T up to
date with low-rank (Woodbury) updates, so one add or remove costs O(N k^2 P) instead of a fresh
determinant per candidate: log det(A + J_x^T J_x) = log det A + log det(I + G_x).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from .errors import CalibError
from .observability import O1, Criterion, Design


@dataclass
class SearchResult:
    indices: np.ndarray  # chosen candidate rows, ascending
    score: float
    iterations: int
    evaluations: int
    history: list[float] = field(default_factory=list)  # best score after each iteration


class SearchMethod(ABC):
    """A way to choose `count` poses out of a Design."""

    name: str = ""
    description: str = ""

    @abstractmethod
    def select(self, design: Design, count: int, crit: Criterion, rng: np.random.Generator,
               iterations: int) -> SearchResult:
        """Indices of `count` distinct candidates with a high crit score."""


def _logdet_chol(M: np.ndarray) -> np.ndarray:
    """log det of a batch of symmetric positive definite matrices (-inf where not positive definite)."""
    sign, ld = np.linalg.slogdet(M)
    return np.where(sign > 0, ld, -np.inf)


class LogDetState:
    """A pose set with A^-1 and all candidates' G = J A^-1 J^T, updated by rank-k steps."""

    REFRESH = 40  # recompute from scratch after this many updates (round-off)

    def __init__(self, design: Design, members: np.ndarray, ridge: float = 0.0):
        self.d = design
        self.ridge = ridge
        self.member = np.zeros(design.n, dtype=bool)
        self.member[members] = True
        self.refresh()

    def refresh(self) -> None:
        A = self.d.info(np.flatnonzero(self.member)) + self.ridge * np.eye(self.d.p)
        sign, ld = np.linalg.slogdet(A)
        if sign <= 0 or not np.isfinite(ld):
            raise CalibError("the candidate poses cannot identify every identifiable parameter "
                             "(singular information matrix); sample wider joint ranges")
        self.logdet = float(ld)
        self.Ainv = np.linalg.inv(A)
        self.Ainv = (self.Ainv + self.Ainv.T) / 2
        flat = self.d.blocks.reshape(-1, self.d.p)
        k = self.d.blocks.shape[1]
        H = (flat @ self.Ainv).reshape(self.d.n, k, self.d.p)
        self.G = np.matmul(H, np.swapaxes(self.d.blocks, 1, 2))
        self.updates = 0

    def add_gains(self) -> np.ndarray:
        """log det change of adding each candidate (members: -inf)."""
        k = self.G.shape[1]
        g = _logdet_chol(np.eye(k) + self.G)
        g[self.member] = -np.inf
        return g

    def remove_losses(self) -> tuple[np.ndarray, np.ndarray]:
        """(member indices, log det change of removing each)."""
        idx = np.flatnonzero(self.member)
        k = self.G.shape[1]
        return idx, _logdet_chol(np.eye(k) - self.G[idx])

    def _update(self, x: int, sign: float) -> None:
        Jx = self.d.blocks[x]  # (k, P)
        k = Jx.shape[0]
        V = self.Ainv @ Jx.T  # (P, k)
        C = np.eye(k) + sign * (Jx @ V)
        s, ld = np.linalg.slogdet(C)
        if s <= 0:
            raise CalibError("removing a pose would make the information matrix singular")
        self.logdet += float(ld)
        Cinv = np.linalg.inv(C)
        self.Ainv = self.Ainv - sign * (V @ Cinv @ V.T)
        U = (self.d.blocks.reshape(-1, self.d.p) @ V).reshape(self.d.n, k, k)  # J_y A^-1 J_x^T
        self.G -= sign * np.matmul(np.matmul(U, Cinv), np.swapaxes(U, 1, 2))
        self.member[x] = sign > 0
        self.updates += 1
        if self.updates >= self.REFRESH:
            self.refresh()

    def add(self, x: int) -> None:
        self._update(x, +1.0)

    def remove(self, x: int) -> None:
        self._update(x, -1.0)

    def gains_of(self, idx: np.ndarray) -> np.ndarray:
        """Exact log det gain of adding each of idx, from A^-1 alone (no G needed)."""
        Jb = self.d.blocks[idx]
        k = Jb.shape[1]
        H = (Jb.reshape(-1, self.d.p) @ self.Ainv).reshape(len(idx), k, self.d.p)
        return _logdet_chol(np.eye(k) + np.matmul(H, np.swapaxes(Jb, 1, 2)))

    def exchange(self) -> bool:
        """Add the best candidate, remove the member whose loss is least; False if that is the new one.

        Losses after the add are computed for the members only; all candidates' G then gets one
        rank-2k update for the net change (+x, -y).
        """
        k = self.G.shape[1]
        x = int(np.argmax(self.add_gains()))
        Jx = self.d.blocks[x]
        V = self.Ainv @ Jx.T
        C = np.eye(k) + Jx @ V
        Cinv = np.linalg.inv(C)
        S = np.append(np.flatnonzero(self.member), x)
        US = (self.d.blocks[S].reshape(-1, self.d.p) @ V).reshape(len(S), k, k)
        GS = self.G[S] - np.matmul(np.matmul(US, Cinv), np.swapaxes(US, 1, 2))
        loss = _logdet_chol(np.eye(k) - GS)
        y = int(S[int(np.argmax(loss))])
        s1, ld1 = np.linalg.slogdet(C)
        if y == x or ld1 + loss.max() <= 1e-10:
            return False
        B = np.vstack([Jx, self.d.blocks[y]])  # (2k, P); A' = A + B^T diag(I, -I) B
        sgn = np.concatenate([np.ones(k), -np.ones(k)])
        W = self.Ainv @ B.T  # (P, 2k)
        M = np.diag(sgn) + B @ W  # S^-1 + B A^-1 B^T (S^-1 = S)
        self.logdet += float(ld1 + loss.max())
        Minv = np.linalg.inv(M)
        self.Ainv = self.Ainv - W @ Minv @ W.T
        U = (self.d.blocks.reshape(-1, self.d.p) @ W).reshape(self.d.n, k, 2 * k)
        self.G -= np.matmul(np.matmul(U, Minv), np.swapaxes(U, 1, 2))
        self.member[x], self.member[y] = True, False
        self.updates += 2
        if self.updates >= self.REFRESH:
            self.refresh()
        return True

    def snapshot(self) -> tuple:
        return self.member.copy(), self.Ainv.copy(), self.G.copy(), self.logdet, self.updates

    def restore(self, snap: tuple) -> None:
        m, Ai, G, ld, u = snap
        self.member, self.Ainv, self.G, self.logdet, self.updates = m.copy(), Ai.copy(), G.copy(), ld, u


def greedy_logdet(design: Design, count: int, batch: int = 64) -> LogDetState:
    """Sequential D-optimal build: add the candidate with the largest log det gain, `count` times.

    Lazy (exact): log det is submodular, so a candidate's last computed gain bounds its gain now;
    only the best bounds are recomputed until the best fresh gain beats every other bound.
    Starts from a tiny ridge (so the first poses have a gain), dropped once the set is full.
    """
    ridge = 1e-6 * float(np.mean(np.sum(design.blocks ** 2, axis=(1, 2)))) / design.p
    st = LogDetState.__new__(LogDetState)
    st.d, st.ridge = design, ridge
    st.member = np.zeros(design.n, dtype=bool)
    st.Ainv = np.eye(design.p) / ridge
    bound = st.gains_of(np.arange(design.n))
    for _ in range(count):
        while True:
            top = np.argpartition(-bound, min(batch, design.n - 1))[:batch]
            top = top[~st.member[top]]
            fresh = st.gains_of(top)
            bound[top] = fresh
            best = int(top[int(np.argmax(fresh))])
            rest = bound.copy()
            rest[top] = -np.inf
            rest[st.member] = -np.inf
            if fresh.max() >= rest.max() - 1e-12:
                break
        Jx = design.blocks[best]
        V = st.Ainv @ Jx.T
        st.Ainv = st.Ainv - V @ np.linalg.solve(np.eye(len(Jx)) + Jx @ V, V.T)
        st.member[best] = True
        bound[best] = -np.inf
    st.ridge = 0.0
    st.refresh()
    return st


class RandomSearch(SearchMethod):
    """The best of `iterations` uniform random draws."""

    name, description = "random", "best of N seeded random draws"

    def select(self, design, count, crit, rng, iterations):
        best, best_s, hist = None, -np.inf, []
        for _ in range(max(1, iterations)):
            idx = np.sort(rng.choice(design.n, size=count, replace=False))
            s = design.score(idx, crit)
            if s > best_s:
                best, best_s = idx, s
            hist.append(best_s)
        return SearchResult(best, best_s, len(hist), len(hist), hist)


class GreedyExchange(SearchMethod):
    """DETMAX-style: a greedy D-optimal start, then excursions (add the best pose, remove the worst).

    An excursion of size 1 that returns to the same set is followed by one of size 2; when that does
    not improve either, the set is a local optimum and the search stops before the iteration cap.
    For criteria other than O1, candidates to add are scored on a random subset of `sample` poses.
    """

    name, description = "greedy", "greedy exchange (DETMAX): add best, remove worst"

    def __init__(self, sample: int = 256):
        self.sample = sample

    def select(self, design, count, crit, rng, iterations):
        st = greedy_logdet(design, count)
        if isinstance(crit, O1):
            return self._logdet(st, iterations)
        return self._generic(design, np.flatnonzero(st.member), crit, rng, iterations)

    def _logdet(self, st: LogDetState, iterations: int) -> SearchResult:
        count = int(st.member.sum())
        hist, it, evals = [], 0, st.d.n * count
        size = 1
        while it < iterations:
            it += 1
            evals += st.d.n + count
            if size == 1:
                if st.exchange():
                    hist.append(0.5 * st.logdet)
                    continue
                size = 2
                hist.append(0.5 * st.logdet)
                continue
            snap = st.snapshot()
            before = st.logdet
            for _ in range(size):
                st.add(int(np.argmax(st.add_gains())))
            for _ in range(size):
                idx, loss = st.remove_losses()
                st.remove(int(idx[np.argmax(loss)]))
            if st.logdet <= before + 1e-10:
                st.restore(snap)
                if size == 2:
                    hist.append(0.5 * st.logdet)
                    break
                size = 2
            else:
                size = 1
            hist.append(0.5 * st.logdet)
        st.refresh()
        return SearchResult(np.flatnonzero(st.member), 0.5 * st.logdet, it, evals, hist)

    def _generic(self, design, members, crit, rng, iterations):
        S = set(int(i) for i in members)
        A = design.info(members)
        cur = crit.score_info(A)
        hist, evals, it = [], 0, 0
        info1 = lambda i: design.blocks[i].T @ design.blocks[i]  # noqa: E731
        while it < iterations:
            it += 1
            pool = np.setdiff1d(rng.choice(design.n, size=min(self.sample, design.n), replace=False),
                                np.fromiter(S, int))
            add_s = [crit.score_info(A + info1(x)) for x in pool]
            x = int(pool[int(np.argmax(add_s))])
            A1 = A + info1(x)
            rem = sorted(S | {x})
            rem_s = [crit.score_info(A1 - info1(y)) for y in rem]
            y = rem[int(np.argmax(rem_s))]
            evals += len(pool) + len(rem)
            new = max(rem_s)
            if y == x or new <= cur + 1e-12:
                hist.append(cur)
                continue  # another random pool next time
            S.add(x)
            S.remove(y)
            A, cur = A1 - info1(y), new
            hist.append(cur)
        idx = np.array(sorted(S))
        return SearchResult(idx, design.score(idx, crit), it, evals, hist)


class SimulatedAnnealing(SearchMethod):
    """Swap a random member for a random non-member; accept worse swaps with falling probability.

    One iteration is one temperature level of `count` proposed swaps; the start temperature is the
    median score change of 32 random swaps, cooled geometrically to a thousandth of it.
    """

    name, description = "anneal", "simulated annealing over pose swaps"

    def select(self, design, count, crit, rng, iterations):
        idx = rng.choice(design.n, size=count, replace=False)
        member = np.zeros(design.n, dtype=bool)
        member[idx] = True
        S = list(idx)
        A = design.info(idx)
        cur = crit.score_info(A)
        info1 = lambda i: design.blocks[i].T @ design.blocks[i]  # noqa: E731

        def propose():
            a = int(rng.integers(count))
            x = int(rng.integers(design.n))
            while member[x]:
                x = int(rng.integers(design.n))
            A2 = A - info1(S[a]) + info1(x)
            return a, x, A2, crit.score_info(A2)

        deltas = [abs(propose()[3] - cur) for _ in range(32)]
        deltas = [d for d in deltas if np.isfinite(d)]
        T0 = float(np.median(deltas)) if deltas else 1.0
        T0 = T0 if T0 > 0 else 1.0
        best, best_s, hist, evals = np.array(S), cur, [], 32
        for level in range(iterations):
            T = T0 * (1e-3) ** (level / max(1, iterations - 1))
            for _ in range(count):
                a, x, A2, s = propose()
                evals += 1
                if s >= cur or (np.isfinite(s) and rng.random() < np.exp((s - cur) / T)):
                    member[S[a]], member[x] = False, True
                    S[a], A, cur = x, A2, s
                    if cur > best_s:
                        best, best_s = np.array(S), cur
            A = design.info(np.array(S))  # drop accumulated round-off
            cur = crit.score_info(A)
            hist.append(best_s)
        best = np.sort(best)
        return SearchResult(best, design.score(best, crit), iterations, evals, hist)


class Genetic(SearchMethod):
    """Population of pose sets: tournament selection, set crossover, swap mutation, elitism.

    One iteration is one generation. A child keeps the poses its parents share and fills up from
    the others; each pose then mutates (swaps for a random non-member) with probability 1/count.
    """

    name, description = "genetic", "genetic algorithm over pose sets"

    def __init__(self, population: int = 40, elite: int = 2):
        self.population, self.elite = population, elite

    def select(self, design, count, crit, rng, iterations):
        pop = [np.sort(rng.choice(design.n, size=count, replace=False)) for _ in range(self.population)]
        fit = np.array([design.score(p, crit) for p in pop])
        evals, hist = len(pop), []

        def pick() -> np.ndarray:
            k = rng.choice(len(pop), size=3, replace=False)
            return pop[k[np.argmax(fit[k])]]

        for _ in range(iterations):
            order = np.argsort(-fit)
            nxt = [pop[i] for i in order[: self.elite]]
            while len(nxt) < self.population:
                a, b = pick(), pick()
                common = np.intersect1d(a, b)
                rest = np.setxor1d(a, b)
                child = np.concatenate([common, rng.choice(rest, size=count - len(common), replace=False)])
                mut = rng.random(count) < 1.0 / count
                if mut.any():
                    outside = np.setdiff1d(rng.choice(design.n, size=min(design.n, 4 * count), replace=False), child)
                    m = min(int(mut.sum()), len(outside))
                    child[np.flatnonzero(mut)[:m]] = rng.choice(outside, size=m, replace=False)
                nxt.append(np.sort(child))
            pop = nxt
            fit = np.array([design.score(p, crit) for p in pop])
            evals += len(pop)
            hist.append(float(fit.max()))
        best = pop[int(np.argmax(fit))]
        return SearchResult(best, float(fit.max()), iterations, evals, hist)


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
