"""The cheapest clear via below a sampled one: what a full evaluation of the shells would find.

The article's via search evaluates every posture of each shell and keeps the best: the clear
compound movement (constraint 7) with the cheapest back-and-forth (the via as close to the
start as possible, especially along dear joints).  A 9-joint shell holds up to 31^9 postures,
so the planner samples it (``via_shell_budget``); a sampled clear via then carries random
offsets on joints the detour does not need (Fig. 4's thumb, which the article says does not
reverse, reverses when its sampled via offset exceeds its net displacement).  The full shells
hold the postures that bring such joints back towards the start, and they rank above the
sampled via whenever they are still clear.  :func:`cheapen_via` finds them: from the clear via,
each joint group's offset from the start is cut to zero, or to half (whole lattice steps, so
the via stays on its lattice), and the best still-clear candidate by the via hierarchy is
taken, until no cut is clear and cheaper.  ``PlannerParams.via_descent`` switches it on (the
article preset); the physical preset keeps the sampled via.

The full shells also hold postures that trade one joint's offset for another's: a cut of one
joint group (to zero, by half or by one lattice step) together with a one-step move of another
group, cheaper whenever the step moved costs less than the steps cut (a digit's step against
an arm joint's, or the joint that clears the way more cheaply).  Cuts alone stop at the first
posture whose every cut collides; with ``exchange`` (``PlannerParams.via_exchange``) the
descent also ranks these trades, so that it reaches the cheaper clear vias that lie beside the
sampled one rather than below it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from prehension.constraints import Choice, Hierarchy
from prehension.search import lattice_dims

#: Most rounds of cuts (each round evaluates at most two candidates a joint group).
MAX_ROUNDS = 32


def cheapen_via(
    hierarchy: Hierarchy,
    best: Choice,
    start: NDArray[np.float64],
    active: Sequence[int],
    step: NDArray[np.float64],
    rng: np.random.Generator,
    coupled: bool = False,
    exchange: bool = False,
) -> tuple[Choice, int]:
    """Cut the via's offsets from the start while the movement stays clear and gets cheaper.

    Args:
        hierarchy: the via hierarchy (movement clear, then the via travel cost).
        best: an acceptable (clear) via.
        start: the start posture [rad], shape (9,).
        active: the joints the via search moves (Table 1 indices).
        step: the via lattice step of each joint [rad], shape (9,).
        rng: breaks ties in the selections.
        coupled: the coupled digit pairs move as one group.
        exchange: also rank the trades: each cut (and a cut by one step) combined with a
            one-step move, either way, of one other group.

    Returns:
        The cheapest clear via found (``best`` itself when no cut is clear and cheaper) and
        how many candidates were ranked.
    """
    groups = lattice_dims(active, coupled)
    evaluated = 0
    for _ in range(MAX_ROUNDS):
        via = best.posture
        cands: list[NDArray[np.float64]] = []
        for group in groups:
            j = group[0]
            steps = int(np.floor(abs(via[j] - start[j]) / step[j] + 1e-9))
            if steps == 0:
                continue
            sign = np.sign(via[j] - start[j])
            cuts = {steps, steps // 2, 1} if exchange else {steps, steps // 2}
            for cut in sorted(cuts - {0}, reverse=True):
                c = via.copy()
                c[group] = via[group] - sign * cut * step[group]
                cands.append(c)
                if exchange:
                    cands.extend(_trades(c, group, groups, step))
        if not cands:
            break
        batch = np.asarray(cands)
        evaluated += len(batch)
        better = hierarchy.select(batch, rng, bound=best.key)
        if better is None or not better.acceptable:
            break
        best = better
    return best, evaluated


def _trades(
    via: NDArray[np.float64],
    cut: Sequence[int],
    groups: Sequence[Sequence[int]],
    step: NDArray[np.float64],
) -> list[NDArray[np.float64]]:
    """``via`` (one group ``cut`` already) with one other group moved by one lattice step,
    each way."""
    out = []
    for group in groups:
        if list(group) == list(cut):
            continue
        for sign in (-1.0, 1.0):
            c = via.copy()
            c[group] = via[group] + sign * step[group]
            out.append(c)
    return out
