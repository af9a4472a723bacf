"""``prehension.grasp``: every level of the grasp hierarchy still importable from it."""

from __future__ import annotations

import importlib

import prehension.grasp as grasp

#: Each public name ``prehension.grasp`` has always offered, and the module it lives in.
HOMES = {
    "ApertureMatch": "prehension.goal_requirements",
    "BodyClear": "prehension.goal_requirements",
    "GraspOnTarget": "prehension.goal_requirements",
    "HandClear": "prehension.goal_requirements",
    "PointAt": "prehension.goal_requirements",
    "TravelCost": "prehension.costs",
    "ViaCost": "prehension.costs",
    "MovementClear": "prehension.movement_check",
    "END_RATIO": "prehension.via_candidates",
    "approach_vias": "prehension.via_candidates",
    "backout_steps": "prehension.via_candidates",
    "repelled_via": "prehension.via_candidates",
    "Constraint": "prehension.constraints",
}


def test_every_name_is_its_home_modules_own() -> None:
    for name, home in HOMES.items():
        assert getattr(grasp, name) is getattr(importlib.import_module(home), name), name


def test_star_import_offers_every_name() -> None:
    assert sorted(grasp.__all__) == sorted(HOMES)


def test_levels_valued_from_the_pads_share_one_batch_context() -> None:
    from prehension.pads_memo import pads_context

    # (A hierarchy asks a context once per batch for levels sharing the function.)
    for level in (grasp.HandClear, grasp.ApertureMatch, grasp.GraspOnTarget):
        assert level.batch_context is pads_context, level.__name__
