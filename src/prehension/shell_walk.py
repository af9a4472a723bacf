"""The shells' selections in turn, walked directly, while the best so far fails.

When the walk along the cost over all shells (:meth:`Hierarchy.select_cheapest
<prehension.constraints.Hierarchy.select_cheapest>`) finds no candidate that meets every
requirement, :func:`prehension.search.diffuse` lets each shell decide in turn: one
:meth:`~prehension.constraints.Hierarchy.select` per shell, bounded by the best so far.  For
a hierarchy of one lazy requirement above one cheap cost (the via's: movement clear, then the
via travel cost) and a bound that fails the requirement, such a selection screens nothing,
ranks the shell's candidates by cost and tie-break, asks the requirement about each in that
order until one meets it, and keeps the least key.  :func:`select_in_turn` asks the same
candidates in the same order and keeps the same least key, without the general selection's
arrays, heaps and per-shell range verdicts: the same choices, the same state left behind.
Once the best meets the requirement, the remaining shells are selected as before.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from prehension.constraints import Choice, Constraint, Hierarchy


def walks_in_turn(hierarchy: Hierarchy) -> bool:
    """Whether :func:`select_in_turn` applies: one lazy requirement above one cheap cost."""
    levels = hierarchy.constraints
    return (
        len(levels) == 2
        and levels[0].kind == "requirement"
        and levels[0].expensive
        and levels[1].kind == "cost"
        and not levels[1].expensive
    )


def select_in_turn(
    hierarchy: Hierarchy,
    joined: NDArray[np.float64],
    parts: Sequence[NDArray[np.float64]],
    ties: NDArray[np.float64],
    best: Choice,
    rng: np.random.Generator,
) -> tuple[Choice, int]:
    """Each shell's :meth:`~prehension.constraints.Hierarchy.select` in turn, bounded by the
    best so far: the same choice, from the same questions in the same order.

    Args:
        hierarchy: a hierarchy that :func:`walks_in_turn`, whose levels value each row of
            ``joined`` as within its own part (:meth:`~prehension.constraints.Hierarchy.joinable`).
        joined: the shells' candidates one after another, shape (n, 9).
        parts: the shells, consecutive row slices of ``joined``.
        ties: the tie-breaks drawn for ``joined``, shape (n,).
        best: the best before the first shell (its key the first bound).
        rng: passed to the selections once the best meets the requirement.

    Returns:
        The best after the last shell and the shell (1-based) where it was found, 0 if
        ``best`` was never beaten.
    """
    if not walks_in_turn(hierarchy):
        raise ValueError(
            "select_in_turn: the hierarchy has not one lazy requirement above one cost"
        )
    level, cost = hierarchy.constraints
    found, begin = 0, 0
    for k, part in enumerate(parts, start=1):
        m = len(part)
        part_ties = ties[begin : begin + m]
        if m and best.key[0] > 0.0:
            better = _walk_shell(hierarchy, level, cost, joined, part, begin, part_ties, best.key)
        elif m:
            better = hierarchy.select(part, rng, bound=best.key, ties=part_ties)
        else:
            better = None
        if better is not None:
            best, found = better, k
        begin += m
    return best, found


def _walk_shell(
    hierarchy: Hierarchy,
    level: Constraint,
    cost: Constraint,
    joined: NDArray[np.float64],
    part: NDArray[np.float64],
    begin: int,
    ties: NDArray[np.float64],
    bound: tuple[float, ...],
) -> Choice | None:
    """One shell's selection under a ``bound`` that fails the requirement.

    Nothing is screened (the bound fails the level above the cost), so every candidate's
    optimistic key is (0, cost, tie-break); the candidates are asked in that order (on
    equal keys the first), each while no candidate asked has a key below the next one's
    optimistic key; the least key asked (on equal keys the first) is the answer if it is
    below ``bound``.
    """
    m = len(part)
    costs = np.asarray(cost.evaluate(part), dtype=np.float64).reshape(m)
    order = np.lexsort((np.arange(m), ties, costs)).tolist()
    cl, tl = costs.tolist(), ties.tolist()
    least: tuple[tuple[float, ...], int, float] | None = None  # (key, row, value)
    for n, r in enumerate(order):
        key = (0.0, cl[r], tl[r])
        if least is not None:
            if least[0] < key:
                break
            if key >= bound:
                return None
        value = float(level.evaluate_at(joined, begin + r))
        hierarchy.expensive_calls += 1
        if n == 0 and value == 0.0:
            least = (key, r, value)  # (met at once: the answer, as the selection returns it)
            break
        item = ((value, cl[r], tl[r]), r, value)
        if least is None or item[:2] < least[:2]:
            least = item
    if least is None:
        return None
    won, r, value = least
    if won >= bound:
        return None
    values = np.array([value, won[1]])
    return Choice(r, part[r].copy(), values, won, hierarchy.acceptable(values))
