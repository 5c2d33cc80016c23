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
    """log det of a batch of symmetric positive definite matrices (-inf where not positive definite).

    Cholesky is about twice as fast as LU; a batch with a non-definite matrix falls back to slogdet.
    """
    try:
        L = np.linalg.cholesky(M)
        return 2.0 * np.log(np.diagonal(L, axis1=-2, axis2=-1)).sum(-1)
    except np.linalg.LinAlgError:
        sign, ld = np.linalg.slogdet(M)
        return np.where(sign > 0, ld, -np.inf)


class LogDetState:
    """A pose set with its information inverse A^-1 and log det A, changed by rank-k updates."""

    REFRESH = 40  # recompute A^-1 from scratch after this many updates (round-off)
    CHUNK = 2048  # candidates per vectorised gain evaluation (bounds memory)

    def __init__(self, design: Design, members: np.ndarray, ridge: float = 0.0):
        self.d = design
        self.ridge = ridge
        self.member = np.zeros(design.n, dtype=bool)
        self.member[np.asarray(members, dtype=int)] = True
        self.refresh()

    def refresh(self) -> None:
        A = self.d.info(np.flatnonzero(self.member)) + self.ridge * np.eye(self.d.p)
        sign, ld = np.linalg.slogdet(A)
        if sign <= 0 or not np.isfinite(ld):
            raise CalibError("the candidate poses cannot identify every identifiable parameter "
                             "(singular information matrix); sample wider joint ranges")
        self.logdet = float(ld)
        Ainv = np.linalg.inv(A)
        self.Ainv = (Ainv + Ainv.T) / 2
        self.updates = 0

    def _blocks_G(self, idx: np.ndarray) -> np.ndarray:
        """G = J A^-1 J^T of the candidates idx, (len, k, k)."""
        Jb = self.d.blocks[idx]
        H = (Jb.reshape(-1, self.d.p) @ self.Ainv).reshape(Jb.shape)
        return np.matmul(H, np.swapaxes(Jb, 1, 2))

    def gains(self, idx: np.ndarray) -> np.ndarray:
        """Exact log det change of adding each candidate of idx: log det(I + G)."""
        idx = np.asarray(idx, dtype=int)
        k = self.d.blocks.shape[1]
        out = np.empty(len(idx))
        for s in range(0, len(idx), self.CHUNK):
            out[s:s + self.CHUNK] = _logdet_chol(np.eye(k) + self._blocks_G(idx[s:s + self.CHUNK]))
        return out

    def losses(self) -> tuple[np.ndarray, np.ndarray]:
        """(member indices, log det change of removing each: log det(I - G) <= 0)."""
        idx = np.flatnonzero(self.member)
        k = self.d.blocks.shape[1]
        return idx, _logdet_chol(np.eye(k) - self._blocks_G(idx))

    def _update(self, x: int, sign: float) -> None:
        Jx = self.d.blocks[x]  # (k, P)
        V = self.Ainv @ Jx.T  # (P, k)
        C = np.eye(len(Jx)) + sign * (Jx @ V)
        s, ld = np.linalg.slogdet(C)
        if s <= 0:
            raise CalibError("removing a pose would make the information matrix singular")
        self.logdet += float(ld)
        self.Ainv = self.Ainv - sign * (V @ np.linalg.solve(C, V.T))
        self.member[x] = sign > 0
        self.updates += 1
        if self.updates >= self.REFRESH:
            self.refresh()

    def add(self, x: int) -> None:
        self._update(x, +1.0)

    def remove(self, x: int) -> None:
        self._update(x, -1.0)

    def exchange(self, pool: np.ndarray) -> bool:
        """Add the best candidate of `pool`, then remove the member whose loss is least.

        Returns False (and leaves the set as it was) when that would not raise log det.
        """
        pool = pool[~self.member[pool]]
        if not len(pool):
            return False
        g = self.gains(pool)
        x = int(pool[int(np.argmax(g))])
        self.add(x)
        idx, loss = self.losses()
        y = int(idx[int(np.argmax(loss))])
        if y == x or g.max() + loss.max() <= 1e-10:
            self.remove(x)
            return False
        self.remove(y)
        return True


def greedy_logdet(design: Design, count: int, rng: np.random.Generator, sample: int | None = None) -> LogDetState:
    """Sequential D-optimal build: `count` times, add the candidate with the largest log det gain.

    Each step scores a random subset of the candidates ("stochastic greedy"; its size N/count * ln 100
    keeps within 1 % of plain greedy's guarantee in expectation), or all of them when N is small.
    Starts from a tiny ridge (so the first poses have a gain), dropped once the set is full.
    """
    ridge = 1e-6 * float(np.mean(np.sum(design.blocks ** 2, axis=(1, 2)))) / design.p
    st = LogDetState(design, np.array([], dtype=int), ridge=ridge)
    m = sample or max(512, int(np.ceil(design.n / count * np.log(100))))
    for _ in range(count):
        free = np.flatnonzero(~st.member)
        pool = free if len(free) <= m else np.sort(rng.choice(free, size=m, replace=False))
        st.add(int(pool[int(np.argmax(st.gains(pool)))]))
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
    """DETMAX-style exchange from a greedy D-optimal start: add the best pose, remove the worst.

    An iteration scores a random subset of `sample` candidates for the pose to add (all of them
    when there are fewer); after `patience` subsets in a row without an improving exchange, the
    same step over every candidate decides: no improvement there either means a local optimum,
    and the search stops before the iteration cap. For criteria other than O1 the exchange runs on that criterion with
    a random subset of candidates per step, starting from the O1 design.
    """

    name, description = "greedy", "greedy exchange (DETMAX): add best, remove worst"

    def __init__(self, sample: int = 512, patience: int = 3):
        self.sample, self.patience = sample, patience

    def select(self, design, count, crit, rng, iterations):
        st = greedy_logdet(design, count, rng)
        if isinstance(crit, O1):
            return self._logdet(st, rng, iterations)
        return self._generic(design, np.flatnonzero(st.member), crit, rng, iterations)

    def _logdet(self, st: LogDetState, rng: np.random.Generator, iterations: int) -> SearchResult:
        n = st.d.n
        hist, evals, it = [], 0, 0
        everyone = np.arange(n)
        misses = 0
        while it < iterations:
            it += 1
            pool = everyone if n <= self.sample else rng.choice(n, size=self.sample, replace=False)
            evals += len(pool)
            ok = st.exchange(pool)
            misses = 0 if ok else misses + 1
            if not ok and len(pool) < n and misses >= self.patience:
                evals += n
                ok = st.exchange(everyone)
                misses = 0
            hist.append(0.5 * st.logdet)
            if not ok and (len(pool) == n or misses == 0):
                break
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
