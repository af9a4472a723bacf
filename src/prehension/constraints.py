"""Constraints, constraint hierarchies and elimination by aspects (Tversky 1972).

A task is an ordered list of :class:`Constraint` objects, most important first.  Each reports,
for a batch of candidate postures, either how far each candidate is from satisfying it (a
*requirement*: 0 when satisfied within its tolerance) or a *cost*.  Candidates are compared
level by level from the top: a later level only separates candidates that are equal on every
earlier one, and remaining ties are broken by the caller's seeded generator.  That is a
lexicographic order on the vector of level values, which :meth:`Hierarchy.select` finds
without computing every value of every candidate: expensive levels (MuJoCo collision queries)
are computed lazily, best candidates first, exactly as the article's self-terminating checks
would rank them.

A user writes a new task by subclassing :class:`Constraint` (see
:class:`prehension.goal_requirements.PointAt` for the 1995 pointing task) and listing the
constraints in a :class:`Hierarchy`; the search (:mod:`prehension.search`) does not change.
"""

from __future__ import annotations

import heapq
from abc import ABC, abstractmethod
from collections.abc import Hashable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

Kind = Literal["requirement", "cost"]


class Constraint(ABC):
    """One level of a constraint hierarchy.

    Subclasses set :attr:`name`, :attr:`kind` and :attr:`expensive` and implement
    :meth:`evaluate` over a batch of postures.

    Attributes:
        name: shown in plans and errors.
        kind: ``"requirement"`` (values >= 0, 0 when satisfied) or ``"cost"``.
        expensive: evaluate lazily, one posture at a time (values must then be >= 0).
        screens: a cheap level (a cost over joint angles) that :meth:`Hierarchy.select` may
            compute first, over the whole batch, when every level above it is a requirement
            or a lazy level that the bound meets exactly (value 0): a candidate worse than
            the bound on it cannot beat the bound, so the levels above it are computed only
            for the rest.  The choice is the same either way.
    """

    name: str = "constraint"
    kind: Kind = "requirement"
    expensive: bool = False
    screens: bool = False

    @abstractmethod
    def evaluate(self, postures: NDArray[np.float64]) -> NDArray[np.float64]:
        """Values for postures of shape (n, 9); returns shape (n,)."""

    def evaluate_at(self, postures: NDArray[np.float64], index: int) -> float:
        """The value of one candidate, ``postures[index]``, for lazy evaluation.

        :meth:`Hierarchy.select` calls this with its whole candidate array, shape (n, 9), so
        an expensive level may compute its cheap parts for all candidates at once and reuse
        them; the default evaluates the one row.
        """
        return float(self.evaluate(postures[index : index + 1])[0])

    def evaluate_rows(
        self, postures: NDArray[np.float64], rows: NDArray[np.int64]
    ) -> NDArray[np.float64]:
        """The values of the candidates ``postures[rows]``, bit for bit those that
        :meth:`evaluate` gives them within the whole batch ``postures`` (n, 9).

        :meth:`Hierarchy.select` asks a cheap level only about the candidates still in the
        running.  The default evaluates the whole batch; a level whose values do not depend
        on the rest of the batch evaluates the rows alone.
        """
        return np.asarray(self.evaluate(postures), dtype=np.float64).reshape(len(postures))[rows]

    def batch_context(self, postures: NDArray[np.float64]) -> Hashable | None:
        """What this level's value of a row depends on in the rest of its batch, shape (n, 9):
        a row gets the same value, bit for bit, in any two batches of equal context (``()``:
        a row's value is its own).  ``None`` (the default): not known, so batches are never
        joined for this level (:meth:`Hierarchy.joinable`)."""
        return None

    #: Whether a failing value depends on what was evaluated before (a heuristic state such
    #: as the moment that failed last); whether the value is 0 never may.
    stateful: bool = False

    def snapshot(self) -> object:
        """The state that a stateful level's values depend on (see :attr:`stateful`)."""
        return None

    def restore(self, state: object) -> None:  # noqa: B027 - a level without state
        """Return to a :meth:`snapshot`."""

    def satisfied(self, values: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether each value meets the constraint (costs are always met)."""
        if self.kind == "cost":
            return np.ones(np.shape(values), dtype=bool)
        return np.asarray(values <= 0.0)


@dataclass(frozen=True)
class Choice:
    """The best candidate of a selection.

    Attributes:
        index: its index among the candidates.
        posture: the posture [rad], shape (9,).
        values: its value at every level, shape (levels,).
        key: the lexicographic key it won with (values, then the tie-break).
        acceptable: whether it meets every requirement.
    """

    index: int
    posture: NDArray[np.float64]
    values: NDArray[np.float64]
    key: tuple[float, ...]
    acceptable: bool


@dataclass
class Hierarchy:
    """An ordered list of constraints, most important first.

    Attributes:
        constraints: the levels.
        expensive_calls: how many single-posture evaluations of lazy levels were made.
    """

    constraints: Sequence[Constraint]
    expensive_calls: int = field(default=0)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.constraints)

    def acceptable(self, values: NDArray[np.float64]) -> bool:
        """Whether a full value vector meets every requirement."""
        return all(bool(c.satisfied(np.asarray(values[i]))) for i, c in enumerate(self.constraints))

    def evaluate_all(self, postures: NDArray[np.float64]) -> NDArray[np.float64]:
        """Every level for every posture, shape (n, levels) (no laziness; for tests, reports)."""
        p = np.atleast_2d(postures)
        cols = []
        for c in self.constraints:
            cols.append(np.asarray(c.evaluate(p), dtype=np.float64).reshape(len(p)))
        self.expensive_calls += len(p) * sum(c.expensive for c in self.constraints)
        return np.stack(cols, axis=1)

    def rank(self, values: NDArray[np.float64], rng: np.random.Generator) -> NDArray[np.int64]:
        """Order of candidates by elimination by aspects, best first (full value matrix)."""
        tie = rng.random(len(values))
        keys = [tie] + [values[:, i] for i in reversed(range(values.shape[1]))]
        return np.lexsort(keys)

    def joinable(self, parts: Sequence[NDArray[np.float64]], joined: NDArray[np.float64]) -> bool:
        """Whether every level values each row of ``joined`` (the ``parts`` one after
        another) as within its own part (equal :meth:`Constraint.batch_context`).

        A selection over the joined batch with a bound then chooses what a selection over
        each part in turn, each bounded by the best so far, ends with (the smallest key of
        all; on equal keys the earlier part's), provided no level is
        :attr:`~Constraint.stateful` (whose failing values depend on the order in which
        candidates are asked about), or the choice is 0 at every such level
        (:meth:`select_cheapest`).
        """
        seen: dict[object, object] = {}
        for c in self.constraints:
            context = type(c).batch_context
            if context in seen:
                if seen[context] is None:
                    return False
                continue
            whole = c.batch_context(joined)
            seen[context] = whole
            if whole is None or any(len(b) and c.batch_context(b) != whole for b in parts):
                seen[context] = None
                return False
        return True

    def walks(self) -> bool:
        """Whether :meth:`select_cheapest` applies: requirements that only 0 meets (none
        ranks), above one cheap cost level."""
        if len(self.constraints) < 2:
            return False
        *above, cost = self.constraints
        return (
            cost.kind == "cost"
            and not cost.expensive
            and all(
                c.kind == "requirement" and not bool(np.all(c.satisfied(np.ones(1)))) for c in above
            )
        )

    def select_cheapest(
        self,
        postures: NDArray[np.float64],
        ties: NDArray[np.float64],
        bound: tuple[float, ...] | None = None,
    ) -> tuple[bool, Choice | None]:
        """:meth:`select` with drawn ``ties``, the same choice, for a hierarchy that
        :meth:`walks`, found by walking the candidates in order of the cost; and whether it
        was decided so.

        Every requirement's values are >= 0, so the best candidate that is 0 at each of
        them is the cheapest such (then the smallest tie-break, then the first), and it
        beats every candidate that is not.  The requirements are computed in blocks along
        the cost order, the lazy ones for a block's candidates that meet the cheap ones; the
        first that meets all is the answer.  When none does and the bound meets them all,
        nothing beats the bound.  Otherwise undecided (``False``, ``None``).  Lazy levels
        are asked about other candidates, in another order, than :meth:`select` asks: a
        :attr:`~Constraint.stateful` level ends in another state.
        """
        if not self.walks():
            raise ValueError("select_cheapest: the hierarchy does not walk (see walks)")
        p = np.atleast_2d(postures)
        n, levels = len(p), len(self.constraints)
        if n == 0:
            return True, None
        values = np.full((n, levels), np.nan)
        cost = self.constraints[-1]
        values[:, -1] = np.asarray(cost.evaluate(p), dtype=np.float64).reshape(n)
        rows = np.arange(n)
        # A bound that meets every requirement: only a candidate no costlier can beat it.
        met = bound is not None and all(b == 0.0 for b in bound[: levels - 1])
        if met and bound is not None:
            rows = rows[values[:, -1] <= bound[levels - 1]]
        order = rows[np.lexsort((rows, ties[rows], values[rows, -1]))]
        cheap = [i for i, c in enumerate(self.constraints[:-1]) if not c.expensive]
        lazy = [i for i, c in enumerate(self.constraints[:-1]) if c.expensive]
        begin, size = 0, 64
        while begin < len(order):
            live = order[begin : begin + size]
            begin, size = begin + size, 2 * size
            for i in cheap:
                asked = np.sort(live)  # (asked in ascending rows, kept by row)
                col = self.constraints[i].evaluate_rows(p, asked)
                values[asked, i] = np.asarray(col, dtype=np.float64).reshape(len(asked))
                live = live[values[live, i] == 0.0]
                if not len(live):
                    break
            for j in live.tolist():
                for i in lazy:
                    # (The value kept as a Python float too: the same test, without
                    # reading it back from the array.)
                    value = float(self.constraints[i].evaluate_at(p, j))
                    values[j, i] = value
                    self.expensive_calls += 1
                    if value != 0.0:
                        break
                else:
                    key = (*values[j].tolist(), float(ties[j]))
                    if bound is not None and not key < bound:
                        return True, None
                    full = values[j]
                    choice = Choice(j, p[j].copy(), full.copy(), key, self.acceptable(full))
                    return True, choice
        return met, None

    def snapshot(self) -> list[object]:
        """Every level's :meth:`~Constraint.snapshot`."""
        return [c.snapshot() for c in self.constraints]

    def restore(self, states: list[object]) -> None:
        """Return every level to a :meth:`snapshot`."""
        for c, s in zip(self.constraints, states):
            c.restore(s)

    def select(
        self,
        postures: NDArray[np.float64],
        rng: np.random.Generator,
        bound: tuple[float, ...] | None = None,
        ties: NDArray[np.float64] | None = None,
    ) -> Choice | None:
        """The best candidate by elimination by aspects, computing lazy levels only as needed.

        Args:
            postures: candidates, shape (n, 9).
            rng: breaks ties.
            bound: only a candidate whose key is smaller than this one (a previous best) is
                returned.
            ties: the tie-break draws, shape (n,), where already drawn (``rng.random(n)``);
                ``rng`` is then left alone.

        Returns:
            The best candidate, or ``None`` if there are none or none beats ``bound``.
        """
        p = np.atleast_2d(postures)
        n = len(p)
        if n == 0:
            return None
        levels = len(self.constraints)

        def draw() -> NDArray[np.float64]:
            return rng.random(n) if ties is None else ties

        values = np.full((n, levels), np.nan)
        lazy = [i for i, c in enumerate(self.constraints) if c.expensive]
        # Cheap levels, top down, over the whole batch (a level's values may depend on the
        # batch in the last bit: vectorised and scalar transcendental functions round
        # differently); a level is skipped once no candidate can beat ``bound``.
        alive = np.arange(n)
        screened: set[int] = set()
        if bound is not None:
            alive = self._screen(p, bound, values, screened)
            if not len(alive):
                draw()  # the tie-break draws, as if every candidate were ranked
                return None
        undecided = np.ones(len(alive), dtype=bool)  # of ``alive``: equal to the bound so far
        for i, c in enumerate(self.constraints):
            if c.expensive:
                col = np.zeros(len(alive))  # optimistic: a lazy level's values are >= 0
            elif i in screened:
                col = values[alive, i]
            elif len(alive) == n:
                full = np.asarray(c.evaluate(p), dtype=np.float64).reshape(n)
                values[:, i] = full
                col = full
            else:  # only the candidates still in the running (values as in the whole batch)
                col = np.asarray(c.evaluate_rows(p, alive), dtype=np.float64).reshape(len(alive))
                values[alive, i] = col
            if bound is not None:
                greater = undecided & (col > bound[i])
                undecided &= col == bound[i]
                if greater.any():
                    rest = ~greater
                    alive, undecided = alive[rest], undecided[rest]
                    if not len(alive):
                        draw()  # the tie-break draws, as if every candidate were ranked
                        return None
        tie = draw()
        # Still equal to the bound on every level: the tie-break decides (its last entry).
        keep = alive if bound is None else alive[~undecided | (tie[alive] < bound[levels])]
        if keep.size == 0:
            return None
        # The rest works on the kept candidates alone, in their order (ascending indices):
        # ``opt`` holds their optimistic keys (a lazy level not yet computed counts as 0).
        opt = values[keep]
        opt[np.isnan(opt)] = 0.0
        tk = tie[keep]
        cols = [opt[:, i] for i in range(levels)] + [tk]
        # The best candidate by its optimistic key; when its lazy levels turn out as assumed
        # it is the answer and the rest need no order.
        r = _lex_argmin(cols)
        j = int(keep[r])
        key = (*opt[r].tolist(), float(tk[r]))
        # How many lazy levels (in order) each kept candidate has had evaluated.
        done: dict[int, int] = {}
        while True:
            k = done.get(r, 0)
            if k == len(lazy):
                full = values[j]
                return Choice(j, p[j].copy(), full.copy(), key, self.acceptable(full))
            i = lazy[k]
            value = self.constraints[i].evaluate_at(p, j)
            values[j, i] = value
            done[r] = k + 1
            self.expensive_calls += 1
            if value != 0.0:
                break
        # Worse than assumed: the full optimistic order (with its first entry's key as it
        # was), and the first entry waits with its new key.
        order = lex_order(cols)
        next(order)  # the candidate just evaluated
        opt[r, i] = values[j, i]
        if len(lazy) == 1:
            return self._walk_once(p, values, opt, tk, keep, i, r, order, bound)
        # Walk the candidates in optimistic order; a candidate whose lazy level turns out
        # worse than assumed waits in a small heap until it is the best again.
        waiting: list[tuple[tuple[float, ...], int]] = [((*opt[r].tolist(), float(tk[r])), r)]
        ahead = next(order, None)
        while ahead is not None or waiting:
            if ahead is not None:
                r = ahead
                key = (*opt[r].tolist(), float(tk[r]))
                if waiting and waiting[0][0] < key:
                    key, r = heapq.heappop(waiting)
                else:
                    ahead = next(order, None)
            else:
                key, r = heapq.heappop(waiting)
            if bound is not None and key >= bound:
                return None
            j = int(keep[r])
            k = done.get(r, 0)
            if k == len(lazy):
                full = values[j]
                return Choice(j, p[j].copy(), full.copy(), key, self.acceptable(full))
            i = lazy[k]
            value = self.constraints[i].evaluate_at(p, j)
            values[j, i] = opt[r, i] = value
            done[r] = k + 1
            self.expensive_calls += 1
            heapq.heappush(waiting, ((*opt[r].tolist(), float(tk[r])), r))
        return None

    def _walk_once(
        self,
        p: NDArray[np.float64],
        values: NDArray[np.float64],
        opt: NDArray[np.float64],
        tk: NDArray[np.float64],
        keep: NDArray[np.int64],
        i: int,
        r: int,
        order: Iterator[int],
        bound: tuple[float, ...] | None,
    ) -> Choice | None:
        """:meth:`select`'s walk when level ``i`` is its only lazy one and the kept
        candidate ``r`` (first in ``order``, already taken from it) failed there: the same
        walk, asking the same candidates in the same order.

        A candidate is done once asked, so the first time the least key of those waiting is
        less than the next candidate's optimistic key (or no candidate is left), that least
        one is the answer; until then each candidate in order is asked and waits.
        """
        evaluate = self.constraints[i].evaluate_at
        # The waiting candidates are only ever added to and their least one read: the least
        # entry so far (key, then index, as a heap of them orders them) stands for them all.
        waiting = ((*opt[r].tolist(), float(tk[r])), r)
        least = waiting[0]
        # The candidates asked (rows of ``keep``) and their values, written into ``values``
        # once the walk ends.  (A candidate is asked once: its optimistic row is not read
        # again, nor is it among the rows that the order has still to sort.)
        asked: list[int] = []
        found: list[float] = []
        try:
            for r in order:
                # (The row's key read once as floats, and its new value set in the floats:
                # the same numbers as reading the row again.)
                row = opt[r].tolist()
                row.append(tk.item(r))
                key = tuple(row)
                if least < key:
                    break
                if bound is not None and key >= bound:
                    return None
                value = float(evaluate(p, keep.item(r)))
                asked.append(r)
                found.append(value)
                row[i] = value
                entry = (tuple(row), r)
                if entry < waiting:
                    waiting = entry
                    least = entry[0]
        finally:
            self.expensive_calls += len(asked)
            if asked:
                values[keep[asked], i] = found
        key, r = waiting
        if bound is not None and key >= bound:
            return None
        j = int(keep[r])
        full = values[j]
        return Choice(j, p[j].copy(), full.copy(), key, self.acceptable(full))

    def _screen(
        self,
        postures: NDArray[np.float64],
        bound: tuple[float, ...],
        values: NDArray[np.float64],
        screened: set[int],
    ) -> NDArray[np.int64]:
        """The candidates that the screening levels (:attr:`Constraint.screens`) leave able
        to beat ``bound``; their values go into ``values`` and their indices into
        ``screened``.

        A candidate beats the bound only if it ties it on every level above the first one
        that the bound does not meet exactly; so while every level above a screening level
        is a requirement or a lazy level (values >= 0) at which the bound's value is 0, a
        candidate whose screening value exceeds the bound's is out.
        """
        n = len(postures)
        alive = np.arange(n)
        for i, c in enumerate(self.constraints):
            if c.screens and not c.expensive:
                full = np.asarray(c.evaluate(postures), dtype=np.float64).reshape(n)
                values[:, i] = full
                screened.add(i)
                alive = alive[full[alive] <= bound[i]]
            if not (c.expensive or c.kind == "requirement") or bound[i] != 0.0:
                break
        return alive


#: Candidates that :func:`lex_order` sorts at once, and how many it sets apart to sort
#: first from more.
_SORT_AT_ONCE, _SORT_FIRST = 512, 64


def lex_order(
    cols: Sequence[NDArray[np.float64]], idx: NDArray[np.int64] | None = None
) -> Iterator[int]:
    """The indices in ``np.lexsort(cols[::-1])`` order (columns ``cols``, most significant
    first; on equal keys the smaller index first), produced as they are asked for.

    A walk that stops after a few candidates needs no order of the rest: at the first
    column that tells them apart, the candidates up to its 64th least value come first
    (sorted), and the others are ordered only when the walk reaches them (the same way).

    Args:
        cols: the key columns, each of shape (n,).
        idx: order only these candidates, ascending (default all), which tie on every
            column before the first that differs among them.
    """
    if idx is None:
        idx = np.arange(len(cols[0]))
    # The parts still to order, the next one last (a stack, not nested generators: each
    # index then costs one step, however many parts were set apart before it).
    parts = [idx]
    while parts:
        idx = parts.pop()
        if len(idx) > _SORT_AT_ONCE:
            split = False
            for col in cols:
                sub = col[idx]
                kth = np.partition(sub, _SORT_FIRST - 1)[_SORT_FIRST - 1]
                head = sub <= kth
                if head.all():  # most tie at the 64th least: the least value first
                    head = sub == sub.min()
                    if head.all():
                        continue  # the column ties them all
                if not head.any():  # not a number: NumPy's sort decides
                    break
                parts.append(idx[~head])
                parts.append(idx[head])
                split = True
                break
            if split:
                continue
        if len(idx) > 1:
            idx = idx[np.lexsort([c[idx] for c in reversed(cols)])]
        yield from idx.tolist()


def _lex_argmin(cols: list[NDArray[np.float64]]) -> int:
    """Index of the lexicographically smallest key (columns ``cols``, most significant
    first), the first on a tie (as a stable sort would put it)."""
    idx = np.flatnonzero(cols[0] == cols[0].min())
    for col in cols[1:]:
        if len(idx) == 1:
            break
        sub = col[idx]
        idx = idx[sub == sub.min()]
    return int(idx[0])


class Requirement(Constraint):
    """Convenience base for requirement levels: values >= 0, 0 when met within tolerance."""

    kind: Kind = "requirement"


class Cost(Constraint):
    """Convenience base for cost levels."""

    kind: Kind = "cost"
