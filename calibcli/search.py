"""Pose selection: pick `count` of the candidate poses maximising an observability criterion.

Every method implements `SearchMethod.select`; add one by subclassing and listing it in METHODS.

For O1 everything is a rank-k determinant update (k rows per pose): with A = J^T J of the current
set, adding pose x changes log det A by log det(I + G_x), G_x = J_x A^-1 J_x^T (k x k), removing it
by log det(I - G_x). Scoring every candidate exactly costs N k P^2; the searches instead rank all
candidates by a cheap, exact upper bound and score exactly only those whose bound can still win:
with t_x = tr G_x = <A^-1, J_x^T J_x> (one matrix-vector product against the candidates' packed
J_x^T J_x, precomputed once per design) and concavity of log, log det(I + G_x) <= k log(1 + t_x / k).
Near an optimum that bound is tight (a few % above the exact gain), so scoring the best
LogDetState.SHORTLIST bounds exactly, stopping early once no bound left can win, finds the best of
all N candidates in practice at a fraction of the cost (exactly so whenever it stops early).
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
    evaluations: int  # exact k x k determinant evaluations
    history: list[float] = field(default_factory=list)  # best score after each iteration
    restarts: int = 0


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


class Candidates:
    """Per-design precomputation for the bound: every candidate's J_x^T J_x, packed (N, P(P+1)/2).

    Off-diagonal entries are doubled, so <S, J_x^T J_x> for a symmetric S is packed @ S[triu].
    Stored in float32: the bounds only rank candidates for exact scoring (memory-bound product,
    half the bytes); a relative slack covers the rounding.
    """

    CHUNK = 2048

    def __init__(self, design: Design):
        self.d = design
        p = design.p
        self.iu = np.triu_indices(p)
        w = np.where(self.iu[0] == self.iu[1], 1.0, 2.0)
        self.rows = np.arange(design.n)
        self.packed = np.empty((design.n, len(w)), dtype=np.float32)
        for s in range(0, design.n, self.CHUNK):
            b = design.blocks[s:s + self.CHUNK].astype(np.float32)
            self.packed[s:s + len(b)] = np.matmul(np.swapaxes(b, 1, 2), b)[:, self.iu[0], self.iu[1]] * w

    def restrict(self, rows: np.ndarray) -> "Candidates":
        """The same for the candidates `rows` only (a copy: products over it read less memory)."""
        sub = object.__new__(Candidates)
        sub.d, sub.iu, sub.rows, sub.packed = self.d, self.iu, np.asarray(rows), self.packed[rows]
        return sub

    def bounds(self, Sinv: np.ndarray) -> np.ndarray:
        """(N, m) upper bounds of log det(I + J_x S J_x^T) for each of m symmetric S (m, P, P) (or one)."""
        one = Sinv.ndim == 2
        S = Sinv[None] if one else Sinv
        v = np.ascontiguousarray(S[:, self.iu[0], self.iu[1]].T, dtype=np.float32)
        t = (self.packed @ v).astype(float)
        k = self.d.blocks.shape[1]
        ub = k * np.log1p(np.clip(t, 0.0, None) / k) * (1 + 1e-5) + 1e-9  # slack for float32 rounding
        return ub[:, 0] if one else ub


def _gains_under(design: Design, idx: np.ndarray, Sinv: np.ndarray) -> np.ndarray:
    """Exact log det(I + J_x Sinv J_x^T) of the candidates idx."""
    Jb = design.blocks[idx]
    H = (Jb.reshape(-1, design.p) @ Sinv).reshape(Jb.shape)
    G = np.matmul(H, np.swapaxes(Jb, 1, 2))
    return _logdet_chol(np.eye(Jb.shape[1]) + G)


class LogDetState:
    """A pose set with its information inverse A^-1 and log det A, changed by rank-k updates."""

    REFRESH = 40  # recompute A^-1 from scratch after this many updates (round-off)
    CHUNK = 2048  # candidates per vectorised gain evaluation (bounds memory)
    BATCH = 128  # candidates scored exactly per round of a bounded search
    SHORTLIST = 256  # most (candidate, removal) pairs scored exactly per search, best bounds first

    def __init__(self, design: Design, members: np.ndarray, ridge: float = 0.0,
                 cands: Candidates | None = None):
        self.d = design
        self.ridge = ridge
        self._cands = cands
        self.evaluations = 0
        self.member = np.zeros(design.n, dtype=bool)
        self.member[np.asarray(members, dtype=int)] = True
        self.refresh()

    @property
    def cands(self) -> Candidates:
        if self._cands is None:
            self._cands = Candidates(self.d)
        return self._cands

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

    def _blocks_G(self, idx: np.ndarray, Sinv: np.ndarray | None = None) -> np.ndarray:
        """G = J S J^T of the candidates idx, (len, k, k); S = A^-1 unless given."""
        Jb = self.d.blocks[idx]
        H = (Jb.reshape(-1, self.d.p) @ (self.Ainv if Sinv is None else Sinv)).reshape(Jb.shape)
        return np.matmul(H, np.swapaxes(Jb, 1, 2))

    def gains(self, idx: np.ndarray) -> np.ndarray:
        """Exact log det change of adding each candidate of idx: log det(I + G)."""
        idx = np.asarray(idx, dtype=int)
        out = np.empty(len(idx))
        for s in range(0, len(idx), self.CHUNK):
            out[s:s + self.CHUNK] = _gains_under(self.d, idx[s:s + self.CHUNK], self.Ainv)
        self.evaluations += len(idx)
        return out

    def losses(self) -> tuple[np.ndarray, np.ndarray]:
        """(member indices, log det change of removing each: log det(I - G) <= 0)."""
        idx = np.flatnonzero(self.member)
        k = self.d.blocks.shape[1]
        self.evaluations += len(idx)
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

    def set_members(self, members: np.ndarray) -> None:
        self.member[:] = False
        self.member[np.asarray(members, dtype=int)] = True
        self.refresh()

    def best_swaps(self, ys: np.ndarray, offsets: np.ndarray, shortlist: int | None = None,
                   cands: Candidates | None = None) -> tuple[int, int, float]:
        """The best (x, y, offset_y + gain of x once y is gone) over ALL non-members x and the given y.

        Each y's downdated inverse (A - J_y^T J_y)^-1 comes from Woodbury; every (candidate, y) bound
        comes from one product against the packed blocks; exact scores, best bounds first, while a
        bound can still win, of at most `shortlist` pairs.
        Without removals (ys empty, offsets [0]) it is the best add under A^-1.
        """
        k = self.d.blocks.shape[1]
        if len(ys):
            Jy = self.d.blocks[ys]  # (m, k, P)
            V = np.matmul(self.Ainv, np.swapaxes(Jy, 1, 2))  # (m, P, k)
            C = np.eye(k) - np.matmul(Jy, V)
            S = self.Ainv + np.matmul(V, np.linalg.solve(C, np.swapaxes(V, 1, 2)))
            S = (S + np.swapaxes(S, 1, 2)) / 2
        else:
            S = self.Ainv[None]
        cands = self.cands if cands is None else cands
        ub = cands.bounds(S) + offsets[None, :]  # (rows, m)
        ub[self.member[cands.rows]] = -np.inf
        flat = ub.ravel()
        cap = min(len(flat), self.SHORTLIST if shortlist is None else shortlist)
        top = np.argpartition(-flat, cap - 1)[:cap] if cap < len(flat) else np.arange(len(flat))
        order = top[np.argsort(-flat[top], kind="stable")]
        best = (-1, -1, -np.inf)
        m = S.shape[0]
        for s in range(0, len(order), self.BATCH):
            chunk = order[s:s + self.BATCH]
            if not np.isfinite(flat[chunk[0]]) or flat[chunk[0]] <= best[2]:
                break  # no bound left can beat the best exact score
            xs, js = np.divmod(chunk, m)
            xs = cands.rows[xs]
            Jb = self.d.blocks[xs]
            G = np.matmul(np.matmul(Jb, S[js]), np.swapaxes(Jb, 1, 2))
            g = _logdet_chol(np.eye(k) + G) + offsets[js]
            self.evaluations += len(xs)
            i = int(np.argmax(g))
            if g[i] > best[2]:
                best = (int(xs[i]), int(ys[js[i]]) if len(ys) else -1, float(g[i]))
        return best

    def best_add(self, cands: Candidates | None = None) -> tuple[int, float]:
        x, _, g = self.best_swaps(np.array([], dtype=int), np.zeros(1), cands=cands)
        return x, g

    def exchange(self, pool: np.ndarray) -> bool:
        """DETMAX step: add the best candidate of `pool`, then remove the member whose loss is least.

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


def _ridge(design: Design) -> float:
    b = design.blocks.reshape(design.n, -1)
    return 1e-6 * float(np.einsum("ij,ij->", b, b)) / design.n / design.p


def greedy_logdet(design: Design, count: int, start: np.ndarray | None = None,
                  cands: Candidates | None = None, first: np.ndarray | None = None) -> LogDetState:
    """Sequential D-optimal build: from `start` (default none), add the candidate of largest log det gain.

    Over all candidates, lazily: log det gains only shrink as the set grows (submodularity), so a
    gain scored earlier bounds it now, and so does the trace bound; each step rescores the best
    bounds until a fresh gain beats every bound left (exact greedy), scoring at most
    LogDetState.SHORTLIST (then the best fresh one is taken). `first` are the gains under the bare
    ridge (computed when not given), a valid bound from any start. Starts from a tiny ridge (so
    the first poses have a gain), dropped once the set is full.
    """
    st = LogDetState(design, np.array([], dtype=int), ridge=_ridge(design), cands=cands)
    ub = st.gains(np.arange(design.n)) if first is None else first.copy()
    fresh = np.zeros(design.n, dtype=bool)
    for x in (np.asarray(start, dtype=int) if start is not None else ()):
        st.add(int(x))
    ub[st.member] = -np.inf
    while st.member.sum() < count:
        fresh[:] = False
        scored = 0
        while True:
            rest = np.where(fresh, -np.inf, ub)
            if fresh.any() and ub[fresh].max() >= rest.max():
                break  # a fresh gain beats every bound left: the exact greedy choice
            if scored >= st.SHORTLIST:
                break
            top = np.argpartition(-rest, min(st.BATCH, design.n - 1))[: st.BATCH]
            top = top[np.isfinite(rest[top])]
            if not len(top):
                break
            ub[top] = st.gains(top)
            fresh[top] = True
            scored += len(top)
        x = int(np.argmax(np.where(fresh, ub, -np.inf)))
        st.add(x)
        ub[x] = -np.inf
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
    """Fedorov exchange with DETMAX excursions, restarted from greedy sequential D-optimal builds.

    O1: a run starts from a greedy build (the first from nothing, later ones from `seed` random
    poses); one iteration is one exchange: of the `scan` members whose removal costs least, and
    every candidate, the swap that raises log det most (exact, see the module notes). When none of
    those swaps helps, the same over every member decides; when no swap at all helps (a Fedorov
    local optimum), an excursion adds the 2..`excursion` best poses one at a time and removes as
    many; when that does not help either, the run has converged and the next restart begins.
    The cap counts iterations over all runs; the best set of any run is returned.
    Other criteria: add-best/remove-worst on that criterion over `sample` random candidates per
    step, starting from the O1 greedy build.
    """

    name, description = "greedy", "Fedorov/DETMAX exchange from greedy D-optimal restarts"
    TOL = 1e-9  # smallest log det rise that counts as an improvement
    ACTIVE = 1500  # candidates the cheap swap search ranks (re-chosen from all every ACTIVE_EVERY)
    ACTIVE_EVERY = 10

    def __init__(self, scan: int = 16, excursion: int = 3, restarts: int = 4, seed: int | None = None,
                 sample: int = 512):
        self.scan, self.excursion, self.restarts, self.seed, self.sample = scan, excursion, restarts, seed, sample

    def select(self, design, count, crit, rng, iterations):
        if isinstance(crit, O1):
            return self._logdet(design, count, rng, iterations)
        st = greedy_logdet(design, count)
        return self._generic(design, np.flatnonzero(st.member), crit, rng, iterations)

    def _logdet(self, design: Design, count: int, rng: np.random.Generator, iterations: int) -> SearchResult:
        cands = Candidates(design)
        first = LogDetState(design, np.array([], dtype=int), _ridge(design), cands).gains(np.arange(design.n))
        seed = self.seed or max(1, -(-design.p // design.blocks.shape[1]))  # poses to span P columns
        seed = min(seed, count)
        best, best_ld, hist, it, runs, evals = None, -np.inf, [], 0, 0, design.n
        while runs < max(1, self.restarts) and (it < iterations or runs == 0):
            start = None if runs == 0 else rng.choice(design.n, size=seed, replace=False)
            st = greedy_logdet(design, count, start, cands, first)
            runs += 1
            if st.logdet > best_ld:
                best, best_ld = np.flatnonzero(st.member), st.logdet
            active, since = None, self.ACTIVE_EVERY
            while it < iterations:
                it += 1
                if since >= self.ACTIVE_EVERY:
                    active, since = self._active(st, cands), 0
                since += 1
                ok = self._step(st, cands, active)
                if ok == "all":  # only the scan of every candidate found it: the active set is stale
                    since = self.ACTIVE_EVERY
                if st.logdet > best_ld:
                    best, best_ld = np.flatnonzero(st.member), st.logdet
                hist.append(0.5 * best_ld)
                if not ok:
                    break
            st.refresh()
            if st.logdet > best_ld:
                best, best_ld = np.flatnonzero(st.member), st.logdet
            evals += st.evaluations
        return SearchResult(best, design.score(best, O1()), it, evals, hist, runs - 1)

    def _active(self, st: LogDetState, cands: Candidates) -> Candidates:
        """The ACTIVE candidates of best bound under the current set (where the next swaps are)."""
        if cands.d.n <= self.ACTIVE:
            return cands
        ub = cands.bounds(st.Ainv)
        ub[st.member] = -np.inf
        return cands.restrict(np.sort(np.argpartition(-ub, self.ACTIVE - 1)[: self.ACTIVE]))

    def _step(self, st: LogDetState, cands: Candidates, active: Candidates) -> str:
        """One exchange (a swap, or an excursion when no swap helps); "" at a local optimum.

        Swaps of the `scan` cheapest members with the active candidates first; failing that, of
        every member with them; failing that, of every member with every candidate (the Fedorov
        optimality check). Returns which of those (or the excursion) made the exchange.
        """
        idx, loss = st.losses()
        m = min(self.scan, len(idx))
        worst = np.argsort(-loss, kind="stable")[:m]
        tries = [("active", idx[worst], loss[worst], active), ("members", idx, loss, active),
                 ("all", idx, loss, cands)]
        for what, ys, off, pool in tries:
            if what == "members" and m == len(idx) or what == "all" and pool is active:
                continue
            x, y, delta = st.best_swaps(ys, off, cands=pool)
            if delta > self.TOL:
                st.add(x)
                st.remove(y)
                return what
        saved, before = np.flatnonzero(st.member), st.logdet
        for j in range(2, self.excursion + 1):
            for _ in range(j):
                st.add(st.best_add(cands)[0])
            for _ in range(j):
                idx, loss = st.losses()
                st.remove(int(idx[int(np.argmax(loss))]))
            if st.logdet > before + self.TOL:
                st.refresh()
                if st.logdet > before + self.TOL:
                    return "all"
            st.set_members(saved)
        return ""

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
