"""The goal levels' one-posture paths give exactly the answers of their batch paths.

The hand's check places the object from a lone candidate's memoised pads in floats; the body's
check values one posture without arrays.  Each must change nothing, bit for bit (real
MuJoCo queries).
"""

from __future__ import annotations

import numpy as np
import pytest

from prehension.collision import CollisionChecker
from prehension.grasp import BodyClear, HandClear
from prehension.model import FINGER_JOINTS
from prehension.pads_memo import batch_pads
from prehension.scene import Box, Cylinder, compose
from prehension.search import draw_shells, lattice_dims


@pytest.fixture(scope="module")
def scene():
    return compose(
        Cylinder(pos=(0.0, 0.5), diameter=0.05),
        [Cylinder(pos=(-0.04, 0.40), diameter=0.03), Box(pos=(0.09, 0.5), size=(0.04, 0.04, 0.1))],
    )


def _hand_shells(scene, seed: int) -> np.ndarray:
    """Shells of hands around one clear of the object (many of them clear, many not)."""
    arm = scene.arm
    rng = np.random.default_rng(seed)
    fingers = list(FINGER_JOINTS)
    hands = np.repeat(scene.start[None, :], 400, axis=0)
    hands[:, fingers] = rng.uniform(arm.lower[fingers], arm.upper[fingers], (400, len(fingers)))
    clear = HandClear(CollisionChecker(scene), arm).evaluate(hands) == 0.0
    centre = hands[int(np.flatnonzero(clear)[0])]
    groups = lattice_dims(FINGER_JOINTS, False)
    shells, _, _ = draw_shells(centre, 8, groups, 0.02 * arm.span, arm.lower, arm.upper, 64, rng)
    return shells


@pytest.mark.parametrize("offset", [None, (0.013, -0.021)])
def test_a_lone_candidates_placement_is_the_batchs(scene, offset) -> None:
    """The placement of one candidate in floats (the lazy walk's first asks) is bit for bit
    that of the whole batch's arrays, whether the pads' memo holds the row or not; and every
    candidate asked lazily, before and after the level turns to the whole batch's
    placements, has the value of the batch judged at once (the object placed both ways)."""
    checker = CollisionChecker(scene)
    level = HandClear(checker, scene.arm, 0.3, 0.0005, offset, either_way=True)
    shells = _hand_shells(scene, 4)
    mid, yaw = level._placements(shells)
    rng = np.random.default_rng(5)
    rows = rng.permutation(len(shells))[:200].tolist()
    for i in rows[:50]:  # the memo holds the whole batch's pads
        assert level._placement(shells, i) == (mid[i, 0], mid[i, 1], yaw[i])
    batch_pads(scene.arm, shells[:3].copy())  # another batch: the rows' pads not known
    for i in rows[50:80]:
        assert level._placement(shells, i) == (mid[i, 0], mid[i, 1], yaw[i])
    whole = HandClear(checker, scene.arm, 0.3, 0.0005, offset, either_way=True)
    want = whole.evaluate(shells)
    assert (want > 0.0).sum() > 20 and (want == 0.0).sum() > 20
    lazy = [level.evaluate_at(shells, i) for i in rows]
    assert level._batch is not None and level._batch[2] is not None  # both ways taken
    assert lazy == want[rows].tolist()


@pytest.mark.parametrize(
    ("with_object", "obstacle_clearance"), [(True, 0.0), (True, 0.003), (False, 0.003)]
)
def test_the_body_check_of_one_posture_is_the_batchs(
    scene, with_object: bool, obstacle_clearance: float
) -> None:
    """The body's miss of one posture (the lazy walk's and the family's asks) is bit for bit
    its value within a batch, with and without the object and the obstacles' own
    clearance."""
    checker = CollisionChecker(scene)
    level = BodyClear(checker, 0.0005, with_object, obstacle_clearance)
    rng = np.random.default_rng(11)
    arm = scene.arm
    postures = np.clip(scene.start + rng.normal(0.0, 0.3, (150, 9)), arm.lower, arm.upper)
    want = level.evaluate(postures)
    assert (want > 0.0).sum() > 10 and (want == 0.0).sum() > 10
    # (A level of its own: the first one's memo holds the batch's answers.)
    level = BodyClear(checker, 0.0005, with_object, obstacle_clearance)
    got = [level.evaluate_at(postures, i) for i in range(len(postures))]
    assert all(type(v) is float for v in got)
    assert np.array(got).tobytes() == want.tobytes()
    assert [level.miss(q) for q in postures] == got


@pytest.mark.parametrize("size", [None, 16])
def test_the_collision_levels_memos_answer_as_mujoco(scene, monkeypatch, size) -> None:
    """The body check asked again, and a hand check sharing an earlier one's memo (a later
    round of the same plan), answer bit for bit as fresh levels do, without asking MuJoCo
    again; a memo emptied when full (``size``) still answers right."""
    import prehension.goal_requirements as gr

    if size is not None:
        monkeypatch.setattr(gr, "_MEMO_SIZE", size)
    checker = CollisionChecker(scene)
    arm = scene.arm
    rng = np.random.default_rng(3)
    postures = np.clip(scene.start + rng.normal(0.0, 0.3, (60, 9)), arm.lower, arm.upper)
    body = BodyClear(checker, 0.0005, True, 0.003)
    want = BodyClear(CollisionChecker(scene), 0.0005, True, 0.003).evaluate(postures)
    assert (want > 0.0).sum() > 5 and (want == 0.0).sum() > 5
    assert body.evaluate(postures).tobytes() == want.tobytes()
    calls = checker.calls
    again = [body.evaluate_at(postures, i) for i in range(len(postures))]
    assert np.array(again).tobytes() == want.tobytes()
    assert checker.calls == calls if size is None else checker.calls > calls

    shells = _hand_shells(scene, 4)
    fresh = HandClear(CollisionChecker(scene), arm, 0.3, 0.0005, (0.013, -0.021), True)
    hand_want = fresh.evaluate(shells)
    assert (hand_want > 0.0).sum() > 5 and (hand_want == 0.0).sum() > 5
    memo: dict[tuple[bytes, float, float, float], float] = {}
    first = HandClear(checker, arm, 0.3, 0.0005, (0.013, -0.021), True, memo)
    assert first.evaluate(shells).tobytes() == hand_want.tobytes()
    later = HandClear(checker, arm, 0.3, 0.0005, (0.013, -0.021), True, memo)
    calls = checker.calls
    assert later.evaluate(shells).tobytes() == hand_want.tobytes()
    lazy = [later.evaluate_at(shells, i) for i in range(len(shells))]
    assert lazy == hand_want.tolist()
    assert checker.calls == calls if size is None else checker.calls > calls
    assert size is None or len(memo) <= size
