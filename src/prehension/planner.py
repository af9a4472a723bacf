"""The 2001 model behind one call: the hand's goal, the arm's goal, then the via posture.

A :class:`Planner` is a practising person: it keeps its posture memory and its deadlines
across trials.  Each :meth:`Planner.plan` call runs

1. the hand's subproblem (constraints 1-3) over the finger joints: best-instance retrieval
   over every stored posture, then diffusion 'til the deadline (again around the best hand,
   up to ``hand_rounds`` rounds, if nothing acceptable was found);
2. the arm's subproblem (constraints 4-6) over shoulder, elbow and wrist, likewise, with the
   hand's shape fixed; optionally a sub-grain refinement (see :class:`PlannerParams`);
3. the via posture (constraint 7): if the straight joint-space movement is clear at g
   moments the via is the start; otherwise diffusion, on the via lattice, around the most
   promising via posture for the cheapest back-and-forth that makes the compound movement
   clear, and, if none does, the same for up to ``goal_retries`` other exact grasps of the
   arm;
4. for a box or a mesh, steps 1-2 run for each of the object's antipodal grasp axes
   (:mod:`prehension.grasp_axes`), the goals ranked by travel cost and tried in that order by
   step 3;
5. if no via clears the movement to any candidate goal, a cascade through intermediate
   postures, up to ``cascade_segments`` compound movements (:mod:`prehension.cascade`).

The extensions beyond the article (sub-grain refinement, hand rounds, the via lattice, the via
candidates, via rounds, goal re-choice, cascades, pass/fail tolerances on constraints 2 and
5, the grip clearance, the clearance kept between moments, interval halving, the floor of 100
moments) are parameters of :class:`PlannerParams`, each listed in ``docs/model.md`` with the
setting that gives the article's behaviour: :meth:`PlannerParams.article` sets them all
(:data:`ARTICLE_SETTINGS`), :meth:`PlannerParams.physical` (the default) keeps them.

The result is a frozen :class:`Plan`.  An infeasible task returns a plan with
``feasible=False``, its best attempt and the first constraint it could not meet.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from prehension import validation as v
from prehension.cascade import CascadeTrajectory, Segment, plan_cascade
from prehension.collision import Clearance, CollisionChecker, recheck
from prehension.constraints import Choice, Hierarchy
from prehension.costs import common_time, displacement_deg, travel_cost
from prehension.goal_requirements import HandChecks
from prehension.grasp import (
    ApertureMatch,
    BodyClear,
    GraspOnTarget,
    HandClear,
    MovementClear,
    TravelCost,
    ViaCost,
    approach_vias,
    repelled_via,
)
from prehension.grasp_axes import GraspAxis, GraspOption, grasp_options, rank_goals
from prehension.memory import PostureMemory
from prehension.model import ARM_JOINTS, FINGER_JOINTS
from prehension.movement import Trajectory
from prehension.params import ARTICLE_SETTINGS, DEFAULT_EXPENSE, MIN_MOMENTS, PlannerParams
from prehension.refine import (
    HandMemo,
    arm_alternatives,
    circle_grasp,
    other_hands,
    refine_arm_widening,
    refine_hand,
)
from prehension.scene import Scene, check_start
from prehension.search import SearchOutcome, diffuse, next_deadline, retrieve
from prehension.via_descent import cheapen_via


@dataclass(frozen=True)
class Plan:
    """One planned grasp.

    Attributes:
        feasible: whether every requirement was met and the movement is clear.
        reason: why not, naming the first constraint that failed ("" when feasible).
        start, goal, via: postures [rad], shape (9,), Table 1 order.
        trajectory: the compound movement.
        movement_time: the common movement time [time units].
        levels: each constraint's name and the goal's value, hand then arm then via levels.
        goal_source: ``"retrieval"`` or ``"shell k"`` for the hand and the arm.
        via_source: ``"start"`` (no detour), ``"retrieval"`` or ``"shell k"``.
        deadline_before, deadline_after: goal deadline around this trial.
        via_deadline_before, via_deadline_after: via deadline around this trial.
        postures_evaluated: goal and via candidates ranked.
        collision_queries: MuJoCo collision queries made.
        moments_checked: g, the moments checked along the movement.
        via_cycles: shells the via search visited.
        via_postures_evaluated: via candidates ranked.
        min_distance: smallest geometric clearance along the movement before the final
            moment, on the planner's own moments [m].
        travel_cost: travel cost of the goal from the start (eqs. 3-6).
        planning_s: wall time of goal and via planning [s].
        refined: whether the arm goal was moved off the lattice.
        goal_planning_s: wall time of the goal (hand and arm) alone [s].
        aperture_error: the goal's aperture minus the object's width [m] (constraint 2's
            miss; positive: wider).
        grasp_point_error: distance of the goal's grasp point (the pads' midpoint) from the
            object's centre [m] (constraint 5's miss).
        grasp_axis: the grasp axis the pads take a box or a mesh across (``None`` for a
            cylinder).
        segments: the cascade's compound movements, in order (empty: one movement, from
            ``start`` through ``via`` to ``goal``).
    """

    feasible: bool
    reason: str
    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    via: NDArray[np.float64]
    trajectory: Trajectory
    movement_time: float
    levels: tuple[tuple[str, float], ...]
    goal_source: tuple[str, str]
    via_source: str
    deadline_before: int
    deadline_after: int
    via_deadline_before: int
    via_deadline_after: int
    postures_evaluated: int
    collision_queries: int
    moments_checked: int
    via_cycles: int
    via_postures_evaluated: int
    min_distance: float
    travel_cost: float
    planning_s: float
    refined: bool = False
    goal_planning_s: float = 0.0
    aperture_error: float = float("nan")
    grasp_point_error: float = float("nan")
    grasp_axis: GraspAxis | None = None
    segments: tuple[Segment, ...] = ()


class _GoalFound(NamedTuple):
    """The goal found for one way of taking the object (constraints 1-6)."""

    grasp: GraspOption
    hand: Hierarchy
    hand_out: SearchOutcome
    arm_h: Hierarchy
    arm_out: SearchOutcome
    goal_choice: Choice
    goal: NDArray[np.float64]
    refined: bool
    ok: bool
    body_clear: BodyClear
    on_target: GraspOnTarget
    arm_cost: TravelCost

    @property
    def cost(self) -> float:
        """Travel cost of the whole goal posture: the fingers' (constraint 3) plus the arm's
        (constraint 6)."""
        return float(self.hand_out.choice.values[-1] + self.goal_choice.values[-1])


@dataclass(frozen=True)
class _ViaFound:
    via: NDArray[np.float64]
    ok: bool
    source: str
    shell: int
    cycles: int
    evaluated: int
    clear: MovementClear
    time: float


class Planner:
    """The posture-based planner, with memory and deadlines that persist across trials.

    Args:
        params: model parameters.
        rng: the seeded generator behind every random choice (memory seeding, shell samples,
            ties).
        memory: an initial posture memory; default ``params.memory`` random postures.
    """

    def __init__(
        self,
        params: PlannerParams | None = None,
        rng: np.random.Generator | None = None,
        memory: PostureMemory | None = None,
    ) -> None:
        self.params = params or PlannerParams()
        if rng is None:
            raise v.InvalidInputError("rng", "pass a seeded numpy.random.Generator")
        self.rng = rng
        self._memory = memory
        self.via_memory: PostureMemory | None = None
        self.deadline = self.params.deadline
        self.via_deadline = self.params.deadline
        self._checkers: dict[int, CollisionChecker] = {}

    @property
    def memory(self) -> PostureMemory | None:
        """The goal posture store (created on the first plan)."""
        return self._memory

    def _ensure_memory(self, scene: Scene) -> PostureMemory:
        if self._memory is None:
            arm = scene.arm
            self._memory = PostureMemory.seeded(arm.lower, arm.upper, self.rng, self.params.memory)
        return self._memory

    def checker(self, scene: Scene) -> CollisionChecker:
        """The collision checker of ``scene`` (kept while the planner plans in it)."""
        c = self._checkers.get(id(scene))
        if c is None or c.scene is not scene:
            c = CollisionChecker(scene, grip_clearance=self.params.grip_clearance)
            self._checkers = {id(scene): c}
        return c

    def plan(self, scene: Scene, start: NDArray[np.float64] | None = None) -> Plan:
        """Plan a grasp of ``scene``'s object from ``start`` (default: the scene's start)."""
        t0 = time.perf_counter()
        p = self.params
        arm = scene.arm
        checker = self.checker(scene)
        q0 = scene.start if start is None else _clear_start(checker, start)
        k = np.asarray(p.expense)
        calls0 = checker.calls
        memory = self._ensure_memory(scene)
        stored = memory.array()
        step = p.grain * arm.span
        via_step = p.via_lattice * arm.span
        g = p.g
        deadline_before, via_deadline_before = self.deadline, self.via_deadline

        # 1-6: the hand, then the arm, for each way of taking the object (one for a cylinder;
        # a box's or a mesh's antipodal grasp axes otherwise), best first.
        goals = self._goals(scene, checker, q0, stored, step)
        chosen = goals[0]
        hand, hand_out, arm_h, arm_out = chosen.hand, chosen.hand_out, chosen.arm_h, chosen.arm_out
        goal_choice, goal, refined = chosen.goal_choice, chosen.goal, chosen.refined
        hand_ok = hand_out.choice.acceptable
        arm_ok = goal_choice.acceptable
        found_at_deadline = max(hand_out.shell, arm_out.shell)
        self.deadline = next_deadline(self.deadline, found_at_deadline, hand_ok and arm_ok, g)

        t_goal = time.perf_counter()

        # 7: the via posture; if no movement to the goal is clear, re-choose the goal among
        # the arm's other exact grasps (see PlannerParams.goal_retries).
        if hand_ok and arm_ok:
            found = self._search_via(checker, q0, goal, via_step)
        else:  # the goal already failed: keep the straight movement as the best attempt
            found = self._straight(checker, q0, goal)
        found, chosen = self._other_goals(checker, q0, goals, chosen, found, via_step)
        segments: tuple[Segment, ...] = ()
        if not found.ok and p.cascade_segments > 1:
            # No single via clears the way to any goal: a cascade (see prehension.cascade).
            found, chosen, segments = self._cascade_stage(
                checker, q0, goals, found, stored, via_step
            )
        hand, hand_out, arm_h, arm_out = chosen.hand, chosen.hand_out, chosen.arm_h, chosen.arm_out
        goal_choice, goal, refined = chosen.goal_choice, chosen.goal, chosen.refined
        if hand_ok and arm_ok:
            self.via_deadline = next_deadline(self.via_deadline, found.shell, found.ok, g)
        if found.ok and found.source != "start" and self.via_memory is not None:
            self.via_memory.add(found.via)
        via, via_ok, clear, T = found.via, found.ok, found.clear, found.time
        via_source, via_cycles, via_eval = found.source, found.cycles, found.evaluated
        alpha = displacement_deg(goal, q0)

        t_via = time.perf_counter()
        if segments:
            traj: Trajectory = CascadeTrajectory.of(
                [
                    Trajectory(c.start, c.goal, c.via, c.movement_time, p.seconds_per_unit)
                    for c in segments
                ]
            )
            T = traj.movement_time
            min_dist = _min_distance(checker, traj.moments(len(clear.u) * len(segments))[:-1])
        else:
            traj = Trajectory(q0, goal, via, T, p.seconds_per_unit)
            min_dist = _min_distance(checker, clear.postures(via)[:-1])

        reason = ""
        hand_names = [c.name for c in hand.constraints]
        arm_names = [c.name for c in arm_h.constraints]
        if not hand_ok:
            reason = _first_failed(hand, hand_out.choice.values, "hand")
        elif not arm_ok:
            reason = _first_failed(arm_h, goal_choice.values, "arm")
        elif not via_ok:
            reason = "movement clear: every candidate via posture's movement collides"
        feasible = not reason
        if feasible:
            memory.add(goal)
        levels = (
            tuple(zip(hand_names, hand_out.choice.values.tolist()))
            + tuple(zip(arm_names, goal_choice.values.tolist()))
            + (("movement clear", 0.0 if via_ok else 1.0),)
        )
        evaluated = sum(o.hand_out.evaluated + o.arm_out.evaluated for o in goals) + via_eval
        return Plan(
            feasible=feasible,
            reason=reason,
            start=q0.copy(),
            goal=goal,
            via=via,
            trajectory=traj,
            movement_time=T,
            levels=levels,
            goal_source=(_source(hand_out.shell), _source(arm_out.shell)),
            via_source=via_source,
            deadline_before=deadline_before,
            deadline_after=self.deadline,
            via_deadline_before=via_deadline_before,
            via_deadline_after=self.via_deadline,
            postures_evaluated=evaluated,
            collision_queries=checker.calls - calls0,
            moments_checked=len(clear.u),
            via_cycles=via_cycles,
            via_postures_evaluated=via_eval,
            min_distance=min_dist,
            travel_cost=float(travel_cost(alpha, k, p.instructed_time)),
            planning_s=t_via - t0,
            refined=refined,
            goal_planning_s=t_goal - t0,
            aperture_error=float(arm.aperture(goal)) - chosen.grasp.width,
            grasp_point_error=float(np.linalg.norm(arm.grasp_point(goal) - chosen.grasp.centre)),
            grasp_axis=chosen.grasp.axis,
            segments=segments,
        )

    def _goals(
        self,
        scene: Scene,
        checker: CollisionChecker,
        q0: NDArray[np.float64],
        stored: NDArray[np.float64],
        step: NDArray[np.float64],
    ) -> list[_GoalFound]:
        """Constraints 1-6 for each way of taking the object, best first; if none grasps,
        hand re-choice (:meth:`_other_hand`) for each in that order, then for each the hand
        the resting posture's hand would take (constraints 1-3 counted from its digits), the
        first that grasps then first."""
        # (The hand checks' answers for each way of taking the object, shared by its rounds:
        # a later round meets the same stored hands again.)
        options = grasp_options(scene.target)
        checks: dict[int, HandChecks] = {id(gr): {} for gr in options}
        goals = rank_goals(
            [
                self._goal(scene, checker, q0, stored, step, gr, checks=checks[id(gr)])
                for gr in options
            ]
        )
        if goals[0].ok or not self.params.hand_retries:
            return goals
        # (What re-choice finds for one way of taking the object, kept for the later round:
        # the same candidates recur where both rounds hold the arm alike.)
        memos: dict[int, HandMemo] = {id(g.grasp): HandMemo() for g in goals}
        for i, g in enumerate(goals):
            again = self._other_hand(g, stored, memos[id(g.grasp)])
            if again.ok:
                return [again, *goals[:i], *goals[i + 1 :]]
        fingers = list(FINGER_JOINTS)
        if np.array_equal(q0[fingers], scene.arm.home[fingers]):
            return goals  # the digits are the resting posture's: the same search again
        for i, g in enumerate(goals):
            # A start whose digits lead only to hands the arm cannot place (a hand shaped
            # for a box's faces is rare among the stored ones): the hand of a grasp from
            # rest, the arm still counted from the start.
            again = self._goal(
                scene,
                checker,
                q0,
                stored,
                step,
                g.grasp,
                hand_from=scene.arm.home,
                checks=checks[id(g.grasp)],
            )
            memo = memos[id(g.grasp)]
            # (A first round that took fewer hands than it asked for took every acceptable
            # stored hand or one within the spacing of it, and none grasped: this round's
            # re-choice meets the same stored hands, in another order only.)
            if not again.ok and not memo.exhausted:
                again = self._other_hand(again, stored, memo)
            if again.ok:
                return [again, *goals[:i], *goals[i + 1 :]]
        return goals

    def _goal(
        self,
        scene: Scene,
        checker: CollisionChecker,
        q0: NDArray[np.float64],
        stored: NDArray[np.float64],
        step: NDArray[np.float64],
        grasp: GraspOption,
        hand_from: NDArray[np.float64] | None = None,
        checks: HandChecks | None = None,
    ) -> _GoalFound:
        """Constraints 1-6 for one way of taking the object: the hand's goal, then the arm's.
        ``hand_from``: the posture whose digits the hand's subproblem counts its travel cost
        from and retrieves around (default ``q0``'s).  ``checks``: the hand checks' answers
        of earlier rounds for ``grasp`` (:class:`HandClear`'s ``memo``)."""
        p = self.params
        arm = scene.arm
        k = np.asarray(p.expense)
        hand_q0 = q0.copy()
        if hand_from is not None:
            hand_q0[list(FINGER_JOINTS)] = hand_from[list(FINGER_JOINTS)]
        # 1-3: the hand.
        hand = Hierarchy(
            [
                HandClear(
                    checker,
                    arm,
                    grasp.object_axis,
                    p.goal_clearance,
                    grasp.offset,
                    grasp.either_way,
                    checks,
                ),
                ApertureMatch(arm, grasp.width, *p.aperture_margin, p.rank_aperture),
                TravelCost(FINGER_JOINTS, hand_q0, k, p.instructed_time, "finger travel cost"),
            ]
        )
        cands = np.repeat(hand_q0[None, :], len(stored) + 1, axis=0)
        cands[1:, FINGER_JOINTS] = stored[:, FINGER_JOINTS]

        def hand_search(centre: Choice, retrieved: int = 0) -> SearchOutcome:
            return diffuse(
                hand,
                centre,
                FINGER_JOINTS,
                step,
                arm.lower,
                arm.upper,
                self.deadline,
                self.rng,
                p.shell_budget,
                p.coupled,
                retrieved=retrieved,
                in_range=p.shell_in_range,
            )

        centre = retrieve(hand, cands, self.rng)
        hand_out = hand_search(centre, retrieved=len(cands))
        rounds = 1
        while not hand_out.choice.acceptable and rounds < p.hand_rounds:
            if _hand_stalls(centre, hand_out.choice, p.hand_rounds - rounds):
                break
            # Diffuse again around the best hand found (see PlannerParams.hand_rounds); found
            # after the first round counts as found at the deadline.
            centre = hand_out.choice
            again = hand_search(centre)
            hand_out = SearchOutcome(
                again.choice,
                self.deadline,
                hand_out.evaluated + again.evaluated,
                hand_out.deadline,
            )
            rounds += 1
        if p.refine and not hand_out.choice.acceptable:
            lo, hi = p.aperture_margin
            for excess in (lo + 1e-4, 0.5 * (lo + hi), hi - 1e-4):
                better_hand = refine_hand(arm, hand_out.choice.posture, grasp.width + excess)
                if better_hand is None:
                    continue
                vals = hand.evaluate_all(better_hand[None, :])[0]
                if hand.acceptable(vals):
                    c = hand_out.choice
                    hand_out = SearchOutcome(
                        Choice(c.index, better_hand, vals, c.key, True),
                        hand_out.shell,
                        hand_out.evaluated,
                        hand_out.deadline,
                    )
                    break
        fingers = hand_out.choice.posture[list(FINGER_JOINTS)]

        # 4-6: the arm, with the hand's shape fixed.
        body_clear = BodyClear(
            checker, p.goal_clearance, p.goal_object_clear, p.goal_obstacle_clearance
        )
        on_target = GraspOnTarget(
            arm, grasp.centre, p.grasp_tolerance, grasp.direction, ranked=p.rank_grasp_point
        )
        arm_cost = TravelCost(ARM_JOINTS, q0, k, p.instructed_time, "arm travel cost")
        arm_h = Hierarchy([body_clear, on_target, arm_cost])
        cands = np.repeat(q0[None, :], len(stored) + 1, axis=0)
        cands[1:, ARM_JOINTS] = stored[:, ARM_JOINTS]
        cands[:, FINGER_JOINTS] = fingers
        arm_out = diffuse(
            arm_h,
            retrieve(arm_h, cands, self.rng),
            ARM_JOINTS,
            step,
            arm.lower,
            arm.upper,
            self.deadline,
            self.rng,
            p.shell_budget,
            False,
            retrieved=len(cands),
            in_range=p.shell_in_range,
        )
        goal_choice = arm_out.choice
        goal = goal_choice.posture.copy()
        refined = False
        if p.refine:
            # Within a quarter turn of the lattice's hand angle, else (a start far from the
            # object's side) the whole circle of hand angles.
            better = refine_arm_widening(arm, goal, grasp.centre, arm_cost, body_clear, on_target)
            if better is not None:
                vals = arm_h.evaluate_all(better[None, :])[0]
                if arm_h.acceptable(vals):
                    goal, refined = better, True
                    goal_choice = Choice(goal_choice.index, goal, vals, goal_choice.key, True)
        return _GoalFound(
            grasp,
            hand,
            hand_out,
            arm_h,
            arm_out,
            goal_choice,
            goal,
            refined,
            hand_out.choice.acceptable and goal_choice.acceptable,
            body_clear,
            on_target,
            arm_cost,
        )

    def _other_hand(
        self, found: _GoalFound, stored: NDArray[np.float64], memo: HandMemo | None = None
    ) -> _GoalFound:
        """Hand re-choice (see PlannerParams.hand_retries): no arm posture grasps with the
        chosen hand; the hand's next-best goals, each with the whole circle of hand angles
        (:func:`~prehension.refine.circle_grasp`).
        ``found`` itself if none grasps either.  ``memo``: what re-choice found before for
        the same way of taking the object from the same start (used and extended)."""
        p = self.params
        if found.ok or not found.hand_out.choice.acceptable or not p.hand_retries or not p.refine:
            return found
        arm = found.on_target.arm
        pool = np.repeat(found.goal[None, :], len(stored), axis=0)
        pool[:, FINGER_JOINTS] = stored[:, FINGER_JOINTS]
        lo, hi = p.aperture_margin
        width = found.grasp.width + 0.5 * (lo + hi)
        for other in other_hands(arm, found.hand, pool, width, p.hand_retries, memo=memo):
            # The cheap test, and if this hand grasps, its cheapest clear grasp over the whole
            # family.
            key = other.tobytes()
            if memo is not None and key in memo.grasps:
                better = memo.grasps[key]
            else:
                better = circle_grasp(
                    arm,
                    other,
                    found.grasp.centre,
                    found.arm_cost,
                    found.body_clear,
                    found.on_target,
                )
                if memo is not None:
                    memo.grasps[key] = better
            if better is None:
                continue
            better = better.copy()
            vals = found.arm_h.evaluate_all(better[None, :])[0]
            if not found.arm_h.acceptable(vals):
                continue
            c, g = found.hand_out.choice, found.goal_choice
            hand_vals = found.hand.evaluate_all(other[None, :])[0]
            return found._replace(
                hand_out=replace(
                    found.hand_out, choice=Choice(c.index, other, hand_vals, c.key, True)
                ),
                goal_choice=Choice(g.index, better, vals, g.key, True),
                goal=better,
                refined=True,
                ok=True,
            )
        return found

    def candidate_goals(
        self, scene: Scene, count: int = 3, start: NDArray[np.float64] | None = None
    ) -> list[NDArray[np.float64]]:
        """The hierarchy's best few goal postures for ``scene`` (constraints 1-6 met): each way
        of taking the object's goal, best first, then the arm's other exact grasps, at most
        ``count`` (for an oracle that asks whether any is reachable).  ``start`` (default the
        scene's) is the posture the costs are counted from.  Deadlines and memory are left as
        they were."""
        checker = self.checker(scene)
        stored = self._ensure_memory(scene).array()
        step = self.params.grain * scene.arm.span
        q0 = scene.start if start is None else np.asarray(start, dtype=np.float64)
        goals = self._goals(scene, checker, q0, stored, step)
        out = [g.goal for g in goals if g.ok]
        for g in goals:
            if not g.ok or len(out) >= count:
                break
            out += arm_alternatives(
                scene.arm,
                g.goal,
                g.grasp.centre,
                g.arm_cost,
                g.body_clear,
                count,
                g.on_target,
            )
        return out[:count]

    def _other_goals(
        self,
        checker: CollisionChecker,
        q0: NDArray[np.float64],
        goals: list[_GoalFound],
        chosen: _GoalFound,
        found: _ViaFound,
        via_step: NDArray[np.float64],
    ) -> tuple[_ViaFound, _GoalFound]:
        """Goal re-choice: while no movement is clear, the next way of taking the object and
        each way's other exact grasps (``goal_retries``), in order."""
        p = self.params
        arm = checker.scene.arm
        for option in goals:
            if found.ok or not option.ok:
                break
            if option is not chosen:  # the next way of taking the object
                retry = self._search_via(checker, q0, option.goal, via_step)
                if retry.ok:
                    found, chosen = retry, option
                    break
            if not p.goal_retries:
                continue
            for other in arm_alternatives(
                arm,
                option.goal,
                option.grasp.centre,
                option.arm_cost,
                option.body_clear,
                p.goal_retries,
                option.on_target,
            ):
                retry = self._search_via(checker, q0, other, via_step)
                if retry.ok:
                    found, chosen = (
                        retry,
                        option._replace(
                            goal=other,
                            goal_choice=Choice(
                                option.goal_choice.index,
                                other,
                                option.arm_h.evaluate_all(other[None, :])[0],
                                option.goal_choice.key,
                                True,
                            ),
                        ),
                    )
                    break
        return found, chosen

    def _cascade_stage(
        self,
        checker: CollisionChecker,
        q0: NDArray[np.float64],
        goals: list[_GoalFound],
        found: _ViaFound,
        stored: NDArray[np.float64],
        via_step: NDArray[np.float64],
    ) -> tuple[_ViaFound, _GoalFound, tuple[Segment, ...]]:
        """A cascade to the best goal that has one (see :mod:`prehension.cascade`)."""
        for option in goals:
            if not option.ok:
                break
            segments = self._cascade(checker, q0, option, stored, via_step)
            if segments:
                return (
                    replace(found, ok=True, via=segments[0].via, source="cascade"),
                    option,
                    segments,
                )
        return found, goals[0], ()

    def _cascade(
        self,
        checker: CollisionChecker,
        q0: NDArray[np.float64],
        option: _GoalFound,
        stored: NDArray[np.float64],
        via_step: NDArray[np.float64],
    ) -> tuple[Segment, ...]:
        """A cascade to ``option``'s goal within ``cascade_segments`` (empty if none)."""
        p = self.params
        k = np.asarray(p.expense)

        def cost(frm: NDArray[np.float64], qs: NDArray[np.float64]) -> NDArray[np.float64]:
            return TravelCost(range(9), frm, k, p.instructed_time).evaluate(qs)

        found = plan_cascade(
            lambda a, b: self._search_via(checker, a, b, via_step),
            lambda qs: option.body_clear.evaluate(qs) == 0.0,
            cost,
            checker.scene.arm,
            q0,
            option.goal,
            stored,
            p.cascade_segments,
        )
        return tuple(found or ())

    def _straight(
        self, checker: CollisionChecker, q0: NDArray[np.float64], goal: NDArray[np.float64]
    ) -> _ViaFound:
        """The movement with no detour (the via is the start), and whether it is clear."""
        p = self.params
        k = np.asarray(p.expense)
        if p.instructed_time is not None:
            T = float(p.instructed_time)
        else:
            T = float(common_time(displacement_deg(goal, q0), k))
        moments = p.via_moments or max(p.g, p.min_moments)
        clear = MovementClear(
            checker,
            checker.scene.arm,
            q0,
            goal,
            moments,
            max_clearance=p.moment_clearance,
            refine_depth=p.moment_halvings,
        )
        return _ViaFound(q0.copy(), clear.check(q0), "start", 0, 0, 1, clear, max(T, 1e-6))

    def _search_via(
        self,
        checker: CollisionChecker,
        q0: NDArray[np.float64],
        goal: NDArray[np.float64],
        step: NDArray[np.float64],
    ) -> _ViaFound:
        """Constraint 7: the cheapest via that makes the movement to ``goal`` clear."""
        p = self.params
        arm = checker.scene.arm
        k = np.asarray(p.expense)
        straight = self._straight(checker, q0, goal)
        clear, T = straight.clear, straight.time
        if straight.ok:
            return straight
        via_h = Hierarchy([clear, ViaCost(q0, k, T)])
        if self.via_memory is None:
            self.via_memory = PostureMemory(p.memory)
        extra = [approach_vias(arm, q0, goal)] if p.via_approach else []
        if p.via_repelled:
            extra.append(repelled_via(clear, arm.lower, arm.upper)[None, :])
        vcands = np.vstack((q0[None, :], *extra, self.via_memory.array()))
        joints = range(9) if p.via_digits else ARM_JOINTS
        if not p.via_digits:
            vcands[:, FINGER_JOINTS] = q0[list(FINGER_JOINTS)]

        def run(centre: Choice, retrieved: int = 0) -> SearchOutcome:
            return diffuse(
                via_h,
                centre,
                joints,
                step,
                arm.lower,
                arm.upper,
                self.via_deadline,
                self.rng,
                p.via_shell_budget,
                p.coupled,
                retrieved=retrieved,
                extend_to=p.g if p.via_until_clear else 0,
                in_range=p.shell_in_range,
                passes=p.via_passes,
            )

        most_promising = retrieve(via_h, vcands, self.rng)
        out = run(most_promising, retrieved=len(vcands))
        rounds, evaluated = 1, out.evaluated
        while not out.choice.acceptable and rounds < p.via_rounds:
            # Re-plan from the least colliding via found so far, pushed away from what it
            # runs into (see PlannerParams.via_rounds).
            centre, better = out.choice, None
            if p.via_repelled:
                pushed = repelled_via(clear, arm.lower, arm.upper, via=centre.posture)
                better = via_h.select(pushed[None, :], self.rng, bound=centre.key)
            out = run(better or centre)
            rounds += 1
            evaluated += out.evaluated
        choice = out.choice
        if not choice.acceptable and p.via_repelled:
            # A last push on the least colliding via (often a near miss by then).
            pushed = repelled_via(clear, arm.lower, arm.upper, iterations=60, via=choice.posture)
            choice = via_h.select(pushed[None, :], self.rng, bound=choice.key) or choice
        shell_found = out.shell
        if p.via_descent and choice.acceptable:
            # The cheaper clear vias that full shells would hold (see prehension.via_descent).
            choice, n_cut = cheapen_via(
                via_h, choice, q0, joints, step, self.rng, p.coupled, p.via_exchange
            )
            evaluated += n_cut
            if rounds == 1:  # found where the full search would have found it
                cols = list(joints)
                offset = np.abs(choice.posture - most_promising.posture)[cols] / step[cols]
                shell_found = min(shell_found, int(np.ceil(offset.max() - 1e-9)))
        via = choice.posture.copy()
        if shell_found == 0:
            source = "start" if np.array_equal(via, q0) else "retrieval"
        else:
            source = f"shell {shell_found}"
        return _ViaFound(
            via, choice.acceptable, source, shell_found, out.deadline * rounds, evaluated, clear, T
        )

    def recheck(self, scene: Scene, plan: Plan, factor: int = 10) -> Clearance:
        """Dense re-check of a plan's movement, ``factor`` times finer than the planner's."""
        return recheck(self.checker(scene), plan.trajectory, factor * plan.moments_checked)


def _clear_start(checker: CollisionChecker, start: NDArray[np.float64]) -> NDArray[np.float64]:
    """A start posture given to :meth:`Planner.plan`: within the joint ranges and clear.

    Raises:
        InvalidInputError: naming the joint out of range, or ``start`` if the body overlaps
            something there.
    """
    q0 = np.asarray(check_start(start), dtype=np.float64)
    dist, pair = checker.closest(q0)
    if dist < 0.0:
        raise v.InvalidInputError(
            "start",
            f"the body overlaps something in this posture ({pair[0]} and {pair[1]} by "
            f"{-dist * 1000:.1f} mm); allowed overlap: none",
        )
    return q0


def _hand_stalls(centre: Choice, best: Choice, rounds_left: int) -> bool:
    """Whether more hand rounds would be in vain: the last round, from the clear hand
    ``centre`` to the clear hand ``best``, closed the aperture's miss from the window
    (constraint 2) too slowly for ``rounds_left`` more rounds at that rate to close the rest
    (see PlannerParams.hand_rounds)."""
    if centre.values[0] != 0.0 or best.values[0] != 0.0:
        return False  # a hand that overlaps: its aperture's progress says nothing yet
    gain = float(centre.values[1] - best.values[1])
    return gain <= 0.0 or float(best.values[1]) > gain * rounds_left


def _source(shell: int) -> str:
    return "retrieval" if shell == 0 else f"shell {shell}"


def _first_failed(h: Hierarchy, values: NDArray[np.float64], part: str) -> str:
    for c, val in zip(h.constraints, values):
        if not bool(c.satisfied(np.asarray(val))):
            unit = " m" if c.kind == "requirement" else ""
            return f"{part}: {c.name} not met (off by {float(val):.4g}{unit})"
    return f"{part}: no acceptable posture"


def _min_distance(checker: CollisionChecker, postures: NDArray[np.float64]) -> float:
    if len(postures) == 0:
        return checker.margin
    return float(min(checker.clearance(q) for q in postures))


__all__ = [
    "ARTICLE_SETTINGS",
    "DEFAULT_EXPENSE",
    "MIN_MOMENTS",
    "Plan",
    "Planner",
    "PlannerParams",
]
