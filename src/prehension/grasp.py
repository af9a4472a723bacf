"""The grasp's constraint hierarchies (article constraints 1-7) and the pointing task, by name.

Each level lives with its concept: the goal posture's requirements (constraints 1, 2, 4 and
5, and the pointing task's) in :mod:`prehension.goal_requirements`, their pads computed once
per batch in :mod:`prehension.pads_memo`; the travel costs (constraints 3 and 6, via level
(b)) in :mod:`prehension.costs`; the movement check (constraint 7, via level (a)) in
:mod:`prehension.movement_check`; the via candidates beside the stored vias in
:mod:`prehension.via_candidates`.  They are all importable from here as well.
"""

from __future__ import annotations

from prehension.constraints import Constraint
from prehension.costs import TravelCost, ViaCost
from prehension.goal_requirements import (
    ApertureMatch,
    BodyClear,
    GraspOnTarget,
    HandClear,
    PointAt,
)
from prehension.movement_check import MovementClear
from prehension.via_candidates import END_RATIO, approach_vias, backout_steps, repelled_via

__all__ = [
    "END_RATIO",
    "ApertureMatch",
    "BodyClear",
    "Constraint",
    "GraspOnTarget",
    "HandClear",
    "MovementClear",
    "PointAt",
    "TravelCost",
    "ViaCost",
    "approach_vias",
    "backout_steps",
    "repelled_via",
]
