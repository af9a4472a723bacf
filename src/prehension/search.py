"""Instance retrieval, diffusion 'til a deadline, and the dynamic deadline (article Fig. 2).

The posture lattice has a step of ``grain`` (1/g) of each joint's range of motion.  Shell
``k`` around a centre holds the lattice postures at Chebyshev distance ``k``: every joint moves
at most ``k`` steps and at least one exactly ``k``.  Shell 0 is the centre itself, the most
promising stored posture found by instance retrieval.  Diffusion visits shells 1, 2, ... up to
the deadline ``d`` and keeps the best posture by the constraint hierarchy.

Sampling rule (the article enumerates every shell, which is impossible for six or nine joints):
a shell with at most ``budget`` postures is enumerated; a larger one is sampled with
``budget`` draws, each choosing one moving dimension and a sign uniformly to sit on the shell's
face (offset exactly +-k) and every other dimension uniformly in [-k, k].  Draws are lattice
postures, so duplicates are possible and counted; postures outside the joint limits are
dropped.  With ``in_range`` the draws come from the shell's postures within the joint limits
only (:func:`in_range_offsets`): far shells, most of whose lattice points lie outside the
ranges, then still get ``budget`` possible postures, as an enumeration of the shell's
possible postures would evaluate them all.  With coupling, index proximal+distal and thumb
proximal+distal share one offset.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import NDArray

from prehension import lattice
from prehension.constraints import Choice, Hierarchy
from prehension.shell_walk import select_in_turn, walks_in_turn

#: Coupled pairs of joints (indices in Table 1 order): index proximal+distal, thumb
#: proximal+distal.
COUPLED_PAIRS: tuple[tuple[int, int], ...] = ((5, 6), (7, 8))


def lattice_dims(active: Sequence[int], coupled: bool) -> list[list[int]]:
    """Groups of joints that move together: one group per search dimension."""
    groups: list[list[int]] = [[j] for j in active]
    if coupled:
        for a, b in COUPLED_PAIRS:
            ga = next((g for g in groups if a in g), None)
            gb = next((g for g in groups if b in g), None)
            if ga is not None and gb is not None and ga is not gb:
                ga.extend(gb)
                groups.remove(gb)
    return groups


def shell_size(k: int, n: int) -> int:
    """Number of lattice points at Chebyshev distance exactly ``k`` in ``n`` dimensions."""
    if k == 0:
        return 1
    return (2 * k + 1) ** n - (2 * k - 1) ** n


def shell_offsets(k: int, n: int, budget: int, rng: np.random.Generator) -> NDArray[np.int64]:
    """Integer offsets of shell ``k``, shape (m, n): all of them, or ``budget`` samples."""
    if k == 0:
        return np.zeros((1, n), dtype=np.int64)
    if shell_size(k, n) <= budget:
        return _enumerated_shell(k, n).copy()
    out = rng.integers(-k, k + 1, size=(budget, n))
    face = rng.integers(0, n, size=budget)
    # (The signs gathered from (k, -k) by whether each draw is below 1/2: the same numbers
    # as choosing between them elementwise.)
    sign = _signs(k).take((rng.random(budget) < 0.5).view(np.uint8))
    face += _row_starts(budget, n)  # (row, face) of the C-order rows
    out.reshape(-1)[face] = sign
    return out


@functools.lru_cache(maxsize=64)
def _signs(k: int) -> NDArray[np.int64]:
    """``[k, -k]`` (made once per shell; read-only)."""
    out = np.array([k, -k], dtype=np.int64)
    out.flags.writeable = False
    return out


@functools.lru_cache(maxsize=64)
def _row_starts(rows: int, n: int) -> NDArray[np.int64]:
    """Where each row of a C-order (rows, n) array starts in its flat order, shape (rows,)
    (computed once per shape; read-only)."""
    out = np.arange(rows, dtype=np.int64) * n
    out.flags.writeable = False
    return out


@functools.lru_cache(maxsize=256)
def _enumerated_shell(k: int, n: int) -> NDArray[np.int64]:
    """Every offset of shell ``k`` in ``n`` dimensions in lexicographic order, shape (m, n)
    (computed once per shell and dimension; read-only)."""
    axes = np.arange(-k, k + 1)
    grid = np.stack(np.meshgrid(*([axes] * n), indexing="ij"), axis=-1).reshape(-1, n)
    out = grid[np.abs(grid).max(axis=1) == k]
    out.flags.writeable = False
    return out


def in_range_offsets(
    k: int,
    low: NDArray[np.int64],
    high: NDArray[np.int64],
    budget: int,
    rng: np.random.Generator,
) -> NDArray[np.int64]:
    """Integer offsets of shell ``k`` within the box ``[low, high]`` per dimension (the steps
    that keep each joint in its range), shape (m, n): all of them when they are at most
    ``budget``, else ``budget`` draws (each dimension uniform within its bounds, then one
    dimension that can reach the face set to +-k, face and sign uniform among those that can).
    An enumerated shell may be shared with earlier calls (read-only).
    """
    n = len(low)
    if k == 0:
        return np.zeros((1, n), dtype=np.int64)
    # (The box's bounds, faces and sizes in Python integers: the same numbers as NumPy's
    # elementwise minimum, maximum and comparisons on these few entries.)
    lo = [a if a > -k else -k for a in low.tolist()]
    hi = [b if b < k else k for b in high.tolist()]
    if any(b < a for a, b in zip(lo, hi)):
        return np.zeros((0, n), dtype=np.int64)
    faces = [2 * d for d, a in enumerate(lo) if a == -k]
    faces += [2 * d + 1 for d, b in enumerate(hi) if b == k]
    if not faces:
        return np.zeros((0, n), dtype=np.int64)
    sizes = [b - a + 1 for a, b in zip(lo, hi)]
    inner = [max(0, min(b, k - 1) - max(a, 1 - k) + 1) for a, b in zip(lo, hi)]
    whole = core = 1
    for a, b in zip(sizes, inner):
        whole, core = whole * a, core * b
    if whole < _EXACT:
        # (Every partial product an integer below 2**53: the products of the sizes as
        # floats are exact in any order, and so is their difference.)
        small = whole - core <= budget
    else:
        small = (
            float(
                np.prod(np.array(sizes, dtype=np.float64))
                - np.prod(np.array(inner, dtype=np.float64))
            )
            <= budget
        )
    if small:
        return _enumerated_box(k, tuple(lo), tuple(hi))
    lo_a = np.array(lo, dtype=np.int64)
    # (Truncation of the non-negative products is their floor.  Each draw is at most
    # 1 - 2**-53 and each size an integer below 2**53, so a product rounds below its size:
    # every offset lies within [lo, hi], and clipping to the box changes none.)
    out = (rng.random((budget, n)) * np.array(sizes, dtype=np.int64)).astype(np.int64)
    out += lo_a
    face = np.array(faces, dtype=np.int64)[rng.integers(0, len(faces), size=budget)]
    # (Each draw's face set in the flat C order of the rows, its sign gathered from the
    # face's parity: the same numbers as the elementwise choice between -k and k.)
    out.reshape(-1)[(face >> 1) + _row_starts(budget, n)] = _signs(-k).take(face & 1)
    return out


#: Integers that products of floats hold exactly.
_EXACT = 2**53


@functools.lru_cache(maxsize=256)
def _enumerated_box(k: int, lo: tuple[int, ...], hi: tuple[int, ...]) -> NDArray[np.int64]:
    """Every offset of shell ``k`` within the box ``[lo, hi]`` in lexicographic order,
    shape (m, n) (computed once per shell and box; read-only)."""
    axes = [np.arange(a, b + 1) for a, b in zip(lo, hi)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(lo))
    out = np.asarray(grid[np.abs(grid).max(axis=1) == k], dtype=np.int64)
    out.flags.writeable = False
    return out


def shell(
    centre: NDArray[np.float64],
    k: int,
    groups: list[list[int]],
    step: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    budget: int,
    rng: np.random.Generator,
    in_range: bool = False,
    bounds: tuple[NDArray[np.int64], NDArray[np.int64]] | None = None,
) -> NDArray[np.float64]:
    """Postures of shell ``k`` around ``centre`` within the joint limits, shape (m, 9);
    ``in_range`` samples among those within the limits only (see the module's note), with
    ``bounds`` the :func:`step_bounds` of ``centre`` where already known."""
    if in_range:
        low, high = bounds or step_bounds(centre, groups, step, lower, upper)
        offsets = in_range_offsets(k, low, high, budget, rng)
    else:
        offsets = shell_offsets(k, len(groups), budget, rng)
    # Each joint's column of offsets (its group's), times its step; joints outside every
    # group keep the centre's angle (column of zeros).
    column = np.full(len(centre), len(groups), dtype=np.int64)
    for dim, group in enumerate(groups):
        column[group] = dim
    # A joint takes one of 2k + 1 angles on the shell, ``centre + offset * step`` (outside
    # every group: ``centre + 0 * 0``): each joint's angles are computed once and the
    # postures gathered from them, the same arithmetic on the same numbers as offsets times
    # steps added to the centre.  The offsets within a joint's limits form an interval.
    width = 2 * k + 1
    factor = np.where(column < len(groups), step, 0.0)
    angles = centre[:, None] + np.arange(-k, k + 1)[None, :] * factor[:, None]  # (9, 2k+1)
    inside = (angles >= lower[:, None] - 1e-12) & (angles <= upper[:, None] + 1e-12)
    padded = np.concatenate((offsets + k, np.full((len(offsets), 1), k)), axis=1)
    index = padded[:, column]
    if not inside.all():
        if not inside.any(axis=1).all():
            return np.zeros((0, len(centre)))
        first = inside.argmax(axis=1)
        last = width - 1 - inside[:, ::-1].argmax(axis=1)
        index = index[((index >= first) & (index <= last)).all(axis=1)]
    # (In C order, as the rest of the planner's arithmetic saw them: a row of a Fortran
    # array is strided, and NumPy's dot products may round strided rows differently.)
    return np.ascontiguousarray(angles.ravel()[index + np.arange(len(centre)) * width])


def draw_shells(
    centre: NDArray[np.float64],
    deadline: int,
    groups: list[list[int]],
    step: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    budget: int,
    rng: np.random.Generator,
    in_range: bool = False,
    bounds: tuple[NDArray[np.int64], NDArray[np.int64]] | None = None,
) -> tuple[NDArray[np.float64], list[int], NDArray[np.float64]]:
    """Shells 1 .. ``deadline`` around ``centre`` and their tie-breaks, drawn from ``rng`` in
    the order that a shell-by-shell search draws them (shell 1's offsets, its ``m_1``
    tie-breaks ``rng.random(m_1)``, shell 2's offsets, ...; none for an empty shell).

    Returns:
        The shells' postures one after another, shape (sum of m_k, 9), each shell's rows
        bit for bit :func:`shell`'s; the shells' sizes m_k; the tie-breaks, shape (sum of
        m_k,).
    """
    n = len(centre)
    if deadline < 1:
        return np.zeros((0, n)), [], np.zeros(0)
    if in_range:
        low, high = bounds or step_bounds(centre, groups, step, lower, upper)
    column = np.full(n, len(groups), dtype=np.int64)
    for dim, group in enumerate(groups):
        column[group] = dim
    # One table of each joint's angles for offsets -deadline .. deadline (as :func:`shell`
    # computes each shell's part of it), and each search dimension's offsets within every
    # joint's limits: an interval, as the angles grow with the offset.
    factor = np.where(column < len(groups), step, 0.0)
    angles = centre[:, None] + np.arange(-deadline, deadline + 1)[None, :] * factor[:, None]
    inside = (angles >= lower[:, None] - 1e-12) & (angles <= upper[:, None] + 1e-12)
    reachable = bool(inside.any(axis=1).all())
    first = inside.argmax(axis=1) - deadline
    last = deadline - inside[:, ::-1].argmax(axis=1)
    fixed = column == len(groups)
    if reachable and fixed.any():  # joints that do not move keep the centre's angle
        reachable = bool((first[fixed] <= 0).all() and (last[fixed] >= 0).all())
    # Each search dimension's offsets within every limit, [lo, hi]; a shell's rows are
    # tested only where a limit cuts it (lo > -k or hi < k), a small shell's across every
    # dimension at once when several are cut (the same rows: the others' offsets lie in
    # [-k, k]).
    dims = len(groups)
    first_at, last_at = first.tolist(), last.tolist()
    lo_list = [max(first_at[j] for j in g) for g in groups]
    hi_list = [min(last_at[j] for j in g) for g in groups]
    lo, hi = np.array(lo_list, dtype=np.int64), np.array(hi_list, dtype=np.int64)
    lo_max, hi_min = max(lo_list), min(hi_list)
    drawn, sizes, ties = [], [], []
    for k in range(1, deadline + 1):
        if in_range:
            offsets = in_range_offsets(k, low, high, budget, rng)
        else:
            offsets = shell_offsets(k, dims, budget, rng)
        if not reachable:
            offsets = offsets[:0]
        elif lo_max > -k or hi_min < k:  # the rows within every limit
            cut = [d for d in range(dims) if lo_list[d] > -k or hi_list[d] < k]
            if len(cut) > 2 and len(offsets) <= 256:
                keep = ((offsets >= lo) & (offsets <= hi)).all(axis=1)
            else:
                keep = None
                for d in cut:
                    col = offsets[:, d]
                    ok = (col >= lo_list[d]) & (col <= hi_list[d])
                    keep = ok if keep is None else keep & ok
            # (The rows kept, in order; some dimension is cut, so ``keep`` is set.)
            offsets = np.compress(cast(NDArray[np.bool_], keep), offsets, axis=0)
        if len(offsets):
            drawn.append(offsets)
            ties.append(rng.random(len(offsets)))
        sizes.append(len(offsets))
    if not drawn:
        return np.zeros((0, n)), sizes, np.zeros(0)
    # Each joint's column gathered from its row of the table (a joint outside every group
    # takes its offset-0 entry), then the postures row by row.
    # (Each shell's offsets shifted into the table's columns, dimension by dimension.)
    steps = np.empty((dims, sum(sizes)), dtype=np.int64)  # (dims, m)
    begin = 0
    for offsets in drawn:
        end = begin + len(offsets)
        np.add(offsets.T, deadline, out=steps[:, begin:end])
        begin = end
    index: list[NDArray[np.int64] | int] = [
        deadline if fixed[j] else steps[column[j]] for j in range(n)
    ]
    columns = np.empty((n, steps.shape[1]))
    for j, at in enumerate(index):
        if isinstance(at, int):
            columns[j] = angles[j, at]
        else:
            lattice.take_into(angles[j], at, columns[j])
    postures = np.ascontiguousarray(columns.T)
    # The table and the columns beside the batch (:mod:`prehension.lattice`).
    lattice.register(postures, columns, angles, index)
    return postures, sizes, np.concatenate(ties)


def step_bounds(
    centre: NDArray[np.float64],
    groups: list[list[int]],
    step: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The fewest and most lattice steps from ``centre`` that keep every joint of each
    group within its range, shape (groups,) each."""
    low = np.array(
        [np.ceil(((lower[g] - centre[g]) / step[g]).max() - 1e-9) for g in groups],
        dtype=np.int64,
    )
    high = np.array(
        [np.floor(((upper[g] - centre[g]) / step[g]).min() + 1e-9) for g in groups],
        dtype=np.int64,
    )
    return low, high


@dataclass(frozen=True)
class SearchOutcome:
    """What one diffusion found.

    Attributes:
        choice: the best posture and its level values.
        shell: where it was found (0: the retrieved instance itself).
        evaluated: candidate postures ranked (retrieval plus generated).
        deadline: the deadline the search ran to.
    """

    choice: Choice
    shell: int
    evaluated: int
    deadline: int


def retrieve(
    hierarchy: Hierarchy, candidates: NDArray[np.float64], rng: np.random.Generator
) -> Choice:
    """Best-instance retrieval: every candidate is judged; the best is the most promising."""
    choice = hierarchy.select(candidates, rng)
    if choice is None:  # pragma: no cover - only for an empty store, which callers prevent
        raise ValueError("no candidates to retrieve from")
    return choice


def diffuse(
    hierarchy: Hierarchy,
    start: Choice,
    active: Sequence[int],
    step: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    deadline: int,
    rng: np.random.Generator,
    budget: int,
    coupled: bool = False,
    retrieved: int = 0,
    extend_to: int = 0,
    in_range: bool = False,
    passes: int = 1,
) -> SearchOutcome:
    """Diffusion 'til a deadline around the most promising posture ``start``.

    Args:
        hierarchy: the task's constraints.
        start: the retrieved most promising posture (shell 0).
        active: joints that the search moves (Table 1 indices).
        step: lattice step of each joint [rad], shape (9,).
        lower, upper: joint limits [rad], shape (9,).
        deadline: last shell to visit.
        rng: draws shell samples and breaks ties.
        budget: most postures evaluated per shell.
        coupled: couple index and thumb proximal+distal joints.
        retrieved: how many postures retrieval already evaluated (added to the count).
        extend_to: when nothing acceptable is found by ``deadline``, go on shell by shell up
            to this shell until something is (the deadline raised by one each time); the
            outcome's ``deadline`` is then the last shell visited.  0: stop at ``deadline``.
        in_range: sample each shell among its postures within the joint limits
            (:func:`shell`).
        passes: with ``extend_to``, when nothing acceptable is found by shell ``extend_to``
            either, draw shells 1 .. ``extend_to`` again (fresh samples of each, nearest
            first) until something is, up to this many passes over them in all (1: one).
            A full shell's enumeration would have evaluated every posture by then; a
            sampled one has drawn ``budget`` of each.  What a later pass finds counts as
            found at the deadline reached (``extend_to``).
    """
    groups = lattice_dims(active, coupled)
    best, found, evaluated = start, 0, retrieved
    bounds = step_bounds(start.posture, groups, step, lower, upper) if in_range else None
    # Shells 1 .. deadline are all visited and none depends on what an earlier one chose:
    # drawn first, in the order the shell-by-shell search draws them (a shell's postures,
    # then its tie-breaks), and judged in one selection where the hierarchy allows
    # (:meth:`~prehension.constraints.Hierarchy.joinable`): the same choice from the same
    # draws.
    joined, sizes, ties = draw_shells(
        start.posture, deadline, groups, step, lower, upper, budget, rng, in_range, bounds
    )
    evaluated += len(joined)
    ends = np.cumsum(sizes)
    parts = lattice.parts(joined, sizes)
    decided, choice, joinable = False, None, False
    if len(joined) and hierarchy.joinable(parts, joined):
        joinable = True
        if not any(c.stateful for c in hierarchy.constraints):
            choice = hierarchy.select(joined, rng, bound=best.key, ties=ties)
            decided = True
        elif hierarchy.walks():
            # A stateful level (the via's movement check): the walk along the cost, whose
            # choice is the shells' own when it meets every requirement (else the shells
            # decide, the level as it was before the walk).
            state = hierarchy.snapshot()
            decided, choice = hierarchy.select_cheapest(joined, ties, bound=best.key)
            if not decided:
                hierarchy.restore(state)
        if decided and choice is not None:
            b = int(np.searchsorted(ends, choice.index, side="right"))
            local = choice.index - (int(ends[b - 1]) if b else 0)
            best = Choice(local, choice.posture, choice.values, choice.key, choice.acceptable)
            found = b + 1
    if not decided and joinable and walks_in_turn(hierarchy):
        # (The same selections shell by shell, walked directly: :mod:`prehension.shell_walk`.)
        best, k = select_in_turn(hierarchy, joined, parts, ties, best, rng)
        found = k or found
    elif not decided:
        for k, (cands, m, e) in enumerate(zip(parts, sizes, ends.tolist()), start=1):
            if m:
                better = hierarchy.select(cands, rng, bound=best.key, ties=ties[e - m : e])
                if better is not None:
                    best, found = better, k
    k = deadline
    while k < extend_to and not best.acceptable:
        k += 1
        cands = shell(start.posture, k, groups, step, lower, upper, budget, rng, in_range, bounds)
        evaluated += len(cands)
        better = hierarchy.select(cands, rng, bound=best.key)
        if better is not None:
            best, found = better, k
    reached = max(deadline, k)
    for _ in range(1, passes if extend_to > 0 else 1):
        if best.acceptable:
            break
        for j in range(1, extend_to + 1):
            cands = shell(
                start.posture, j, groups, step, lower, upper, budget, rng, in_range, bounds
            )
            evaluated += len(cands)
            better = hierarchy.select(cands, rng, bound=best.key)
            if better is not None:
                best, found = better, reached
                if best.acceptable:
                    break
    return SearchOutcome(best, found, evaluated, reached)


def next_deadline(deadline: int, found_shell: int, acceptable: bool, g: int) -> int:
    """The dynamic deadline rule: -1 when the best came before the deadline, else +1.

    Bounded to [0, g].  "Else" covers a best found at the deadline and nothing acceptable.
    """
    if acceptable and found_shell < deadline:
        return max(0, deadline - 1)
    return min(g, deadline + 1)
