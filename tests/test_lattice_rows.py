"""Row ranges and row subsets of a drawn batch of shells (:mod:`prehension.lattice`): the
joints that vary in them, the complex exponentials gathered for them and the pads of a few
rows (:func:`prehension.pads_memo.rows_pads`), each as computed from the rows themselves."""

from __future__ import annotations

import numpy as np
import pytest

from prehension import lattice
from prehension.model import ARM_JOINTS, FINGER_JOINTS, varying_joints
from prehension.pads_memo import rows_pads
from prehension.scene import Cylinder, compose
from prehension.search import draw_shells, lattice_dims


@pytest.fixture(scope="module")
def arm():
    return compose(Cylinder(pos=(0.0, 0.5), diameter=0.04)).arm


def _bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a).tobytes()


def _batches(arm, rng, count):
    """Drawn batches of shells around random centres (hand, arm and all joints), with their
    shells' sizes."""
    for t in range(count):
        active = (FINGER_JOINTS, ARM_JOINTS, range(9))[t % 3]
        groups = lattice_dims(active, bool(t % 2))
        centre = rng.uniform(arm.lower, arm.upper)
        if t % 4 == 0:  # at a limit: the far shells are cut, some joints never move
            centre[list(active)[0]] = arm.lower[list(active)[0]]
        step = rng.choice([0.01, 0.03]) * arm.span
        deadline = int(rng.integers(1, 16))
        joined, sizes, _ = draw_shells(
            centre, deadline, groups, step, arm.lower, arm.upper, 256, rng
        )
        if len(joined) >= 2:
            yield joined, sizes


def test_the_joints_varying_in_row_ranges_are_those_of_the_rows(arm) -> None:
    rng = np.random.default_rng(5)
    for joined, sizes in _batches(arm, rng, 45):
        ends = np.cumsum(sizes).tolist()
        ranges = [(e - m, e) for m, e in zip(sizes, ends) if m]
        ranges += [(0, len(joined)), (1, 2), (0, 1), (len(joined) - 2, len(joined))]
        ranges += [tuple(sorted(rng.integers(0, len(joined) + 1, size=2))) for _ in range(5)]
        for _ in range(2):  # asked again, through new views of the same rows
            for a, b in ranges:
                rows = joined[a:b]
                want = (rows != rows[0]).any(axis=0) if len(rows) else np.zeros(9, bool)
                got = lattice.varying(rows)
                assert got is not None and np.array_equal(got, want), (a, b)
                got[:] = ~got  # the caller's copy: the next answer is unchanged
                assert np.array_equal(varying_joints(rows), want)


def test_a_view_of_an_earlier_batch_is_not_taken_for_the_next_one(arm) -> None:
    rng = np.random.default_rng(6)
    batches = _batches(arm, rng, 30)
    first = next(b for b, _ in batches if len(b) > 8)
    view = first[2:6]
    assert lattice.varying(view) is not None  # asked while ``first`` is the batch
    second = next(b for b, _ in batches if len(b) > 8)  # drawn after it
    assert lattice.varying(view) is None and not lattice.holds(view)
    assert lattice.holds(second[2:6])


def test_the_turns_of_some_rows_are_the_complex_exponentials_of_those_rows(arm) -> None:
    rng = np.random.default_rng(7)
    for joined, _ in _batches(arm, rng, 30):
        varying = varying_joints(joined)
        for part in (joined, joined[len(joined) // 3 :]):
            rows = np.sort(rng.choice(len(part), size=max(1, len(part) // 4), replace=False))
            got = lattice.turns(part, varying, rows)
            assert got is not None
            assert _bits(got) == _bits(np.exp(1j * part.copy()[rows][:, varying]).T)
        assert lattice.turns(joined.copy(), varying, np.arange(1)) is None


def test_the_pads_of_a_few_drawn_rows_are_those_of_the_whole_batch(arm) -> None:
    rng = np.random.default_rng(8)
    for joined, _ in _batches(arm, rng, 30):
        index, thumb = arm.pads(joined.copy())  # computed from the numbers alone
        asked = np.zeros(len(joined), dtype=bool)
        for size in (1, 3, len(joined) // 4):
            rows = np.sort(rng.choice(len(joined), size=max(1, size), replace=False))
            ri, rt = rows_pads(arm, joined, rows)  # the rows asked before are kept
            assert _bits(ri) == _bits(index[rows]) and _bits(rt) == _bits(thumb[rows])
            asked[rows] = True
        assert asked.any()


def test_gathers_into_a_given_array_are_numpys_gathers() -> None:
    rng = np.random.default_rng(9)
    for width in (1, 3, 31):
        table = rng.normal(size=(width, 4)) + 1j * rng.normal(size=(width, 4))
        at = rng.integers(0, width, size=257)
        for column in (table[:, 2], table[:, 2].real.copy(), table[:, 0].real):
            out = np.empty((2, len(at)), dtype=column.dtype)
            out[0] = -1.0
            lattice.take_into(column, at, out[1])
            assert _bits(out[1]) == _bits(column[at]) and np.all(out[0] == -1.0)


def test_a_batch_cut_into_its_shells_is_its_row_slices(arm) -> None:
    rng = np.random.default_rng(10)
    for joined, sizes in _batches(arm, rng, 24):
        parts = lattice.parts(joined, sizes)
        ends = np.cumsum(sizes).tolist()
        assert [len(b) for b in parts] == list(sizes)
        for part, m, e in zip(parts, sizes, ends):
            assert part.base is joined and _bits(part) == _bits(joined[e - m : e])
            want = (part != part[0]).any(axis=0) if len(part) else np.zeros(9, bool)
            assert np.array_equal(varying_joints(part), want)
        other = joined.copy()  # not the registered batch: plain slices
        assert not any(lattice.holds(b) for b in lattice.parts(other, sizes) if len(b))
