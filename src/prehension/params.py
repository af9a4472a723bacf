"""Parameters of the 2001 model and its two presets.

:class:`PlannerParams` holds every parameter of the planner: the article's Table 1 values and
each extension beyond the article, one documented field each.  The presets are parameter sets
over the one planner: :meth:`PlannerParams.article` (the algorithm as the article describes
it, :data:`ARTICLE_SETTINGS`) and :meth:`PlannerParams.physical` (the default, which adds what
makes grasps hold in MuJoCo).  ``docs/model.md`` has the table of the presets with the reasons.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from prehension import validation as v
from prehension.model import JOINT_NAMES
from prehension.movement import SECONDS_PER_UNIT

#: Fewest moments checked along a movement by default (g at the article's grain of 0.01).
MIN_MOMENTS = 100

#: Table 1 expense factors used by default: 1.0 for every joint (the arm's middle value).
DEFAULT_EXPENSE: tuple[float, ...] = (1.0,) * 9


#: The fields in which the article preset differs from the physical one, with the article's
#: setting (``docs/model.md`` has the table with the reasons).
ARTICLE_SETTINGS: dict[str, object] = {
    "refine": False,
    "via_grain": None,
    "via_rounds": 1,
    "hand_rounds": 1,
    "goal_retries": 0,
    "rank_aperture": True,
    "rank_grasp_point": True,
    "aperture_margin": (0.0, 0.0),
    "grasp_tolerance": 0.0,
    "goal_clearance": 0.0,
    "grip_clearance": 0.0,
    "via_approach": False,
    "via_repelled": False,
    "moment_clearance": 0.0,
    "moment_halvings": 0,
    "min_moments": 1,
    "cascade_segments": 1,
    "via_until_clear": True,
    "shell_in_range": True,
    "hand_retries": 0,
    "goal_obstacle_clearance": 0.0,
    "via_descent": True,
}


@dataclass(frozen=True)
class PlannerParams:
    """Parameters of the 2001 model (defaults: the article's Table 1).

    Attributes:
        grain: 1/g, the lattice step as a fraction of each joint's range, in [0.0001, 0.5].
        deadline: initial deadline d [search cycles], in [0, g].
        memory: m, how many goal postures are kept, in [1, 100000].
        instructed_time: the common movement time [time units]; ``None`` uses eq. 6.
        expense: expense factors k of the nine joints (Table 1 order), each in (0, 100].
        seconds_per_unit: physical length of one time unit [s].
        shell_budget: most postures evaluated per shell of the goal searches (larger shells
            are sampled).
        via_shell_budget: the same for the via search, whose candidates each cost MuJoCo
            queries along the movement rather than one.
        coupled: couple index proximal+distal and thumb proximal+distal.
        aperture_margin: allowed excess of the aperture over the object width, (low, high) [m].
        grasp_tolerance: allowed distance of the pads' midpoint from the object centre [m].
        refine: after the lattice search, take the arm's goal off the lattice: the cheapest
            (constraint 6) clear (constraint 4) arm posture that puts the grasp point exactly on
            the object's centre with the chosen hand shape (see ``refine_arm``).
        via_moments: moments checked along the movement; ``None`` uses g (the article) but
            never fewer than :data:`MIN_MOMENTS`: with fewer, the clearance that each moment
            must keep for the movement between moments (half the motion since the previous
            one) exceeds the gap the pads leave at the object, and no movement is clear.
        goal_retries: when no movement to the chosen goal is clear, try up to this many other
            arm postures that grasp the object with the same hand shape (the cheapest clear
            members of the family scanned by ``refine_arm``, hand angles at least 15 degrees
            apart); 0 is the article's behaviour (the article lists re-choosing the goal as
            an open challenge).
        goal_clearance: distance the body keeps from everything at the goal [m]; the pads
            end this close to the object, the grip closes them in the physics replay.
        via_rounds: when no clear movement is found by the deadline, diffuse again around the
            least colliding via found, up to this many rounds in all (1: the article's single
            diffusion).
        hand_rounds: when no acceptable hand is found by the deadline, diffuse again around
            the best hand found, up to this many rounds in all (1: the article's single
            diffusion).  Wide objects need the fingers far from any stored posture.  The
            rounds stop early once a round between clear hands closed the aperture's miss
            too slowly for the rounds left to close the rest at that rate (a hand shape
            that is not coming).
        via_grain: lattice step of the via search as a fraction of each joint's range, in
            (0, 0.5]; the via search uses the coarser of this and ``grain``
            (:attr:`via_lattice`).  ``None`` uses ``grain`` alone (one lattice for goal and via,
            as the article's "same basic machinery" reads).  Detours around an obstacle need
            via offsets of 10-40 % of a joint's range, beyond 15 shells of 1 %.
        rank_aperture: constraint 2 as a ranked level: the aperture's distance from the window
            ``aperture_margin`` ranks the hands, and the best by the deadline is taken however
            far it misses (the article: met as closely as the lattice allows); ``False``
            makes the window a pass/fail tolerance (a hand outside it is not acceptable).
        rank_grasp_point: constraint 5 likewise: the grasp point's distance beyond
            ``grasp_tolerance`` from the object's centre ranks the arm postures instead of
            failing them.
        grip_clearance: extra distance the hand's non-distal parts keep from the object at
            the goal [m], in [0, 0.011] (a precision grip: only the pads meet the object;
            :class:`~prehension.collision.CollisionChecker`); 0 is the article's plain
            overlap test.
        via_approach: add the "approach" vias
            (:func:`~prehension.via_candidates.approach_vias`: the hand comes in along its own
            axis, open) to the via retrieval candidates.
        via_repelled: add the via pushed along MuJoCo's distance gradient
            (:func:`~prehension.via_candidates.repelled_via`) to the via retrieval candidates,
            and push the least colliding via once more when no clear via was found.
        via_digits: the via posture moves the digits too (the article's Figs. 3, 4 and 6:
            the fingers' back-and-forth makes the aperture overshoot); ``False`` searches the
            via over shoulder, elbow and wrist only, the digits moving straight to the goal.
        moment_clearance: cap on the clearance each checked moment keeps for the motion since
            the previous moment (half of it) [m], in [0, 0.05]; 0 is the article's overlap
            check at each moment.
        moment_halvings: how many times the interval before a clear but close moment may be
            halved to prove it clear (:class:`~prehension.movement_check.MovementClear`), in
            [0, 10]; 0 checks the moments alone.
        min_moments: fewest moments checked along a movement when ``via_moments`` is
            ``None``, in [1, 100000]: the moments are max(g, ``min_moments``); 1 is the
            article's g moments.
        cascade_segments: most compound movements in a cascade, in [1, 10]: when no single
            via posture clears the movement to any candidate goal, the planner moves through
            intermediate postures chosen by the same machinery (see
            :mod:`prehension.cascade`), each segment a compound movement (eqs. 14-16).  1 is
            the article's single movement (its closing discussion names connected strokes
            through intermediate postures as a remaining challenge).
        goal_object_clear: constraint 4 keeps the arm at its goal clear of the object to
            grasp as well as of the obstacles (both presets); ``False`` checks the obstacles
            and the body itself only, as constraint 4's wording names obstacles alone, and
            leaves the object at the goal to constraint 1 (the hand) and to the movement check.
        via_until_clear: when no via posture makes the movement clear by the via deadline,
            the movement is withheld and the via search goes on with the deadline raised by
            one shell at a time (the article's rule after no acceptable posture) until a
            movement is clear or the deadline reaches g; the next trial's via deadline then
            follows from the one reached.  ``False`` stops at the deadline (the plan is then
            infeasible, or ``via_rounds`` re-centres the search).
        via_passes: with ``via_until_clear``, how many times in all the via search may draw
            its shells 1 .. g (fresh samples of each, nearest first) before the movement is
            withheld, in [1, 1000]; a via found in a later pass counts as found at the
            deadline.  The article evaluates every posture of each shell, so its search has
            judged the whole lattice when the deadline reaches g; a sampled search has drawn
            ``via_shell_budget`` postures of each shell by then.  16 passes draw
            ``shell_budget`` (1024) postures of each via shell in all, as many as a goal
            search samples a shell.  1 (both presets, for speed): one pass, the search
            stops at shell g.  No effect without ``via_until_clear``.
        shell_in_range: a sampled shell (more postures than ``shell_budget`` or
            ``via_shell_budget``) draws its samples among the shell's postures within the
            joint ranges (the article evaluates every possible posture of a shell); ``False``
            draws from the whole lattice shell and drops the draws outside the ranges, so that
            far shells, mostly outside, get few candidates.
        hand_retries: when no arm posture grasps the object with the chosen hand (constraints
            4-5 not met), try up to this many of the hand's next-best goals (stored finger
            postures brought to the aperture window's middle, accepted by constraints 1-3,
            cheapest first), each with the whole circle of the arm's exact grasps; then, if
            none grasps, the hand a grasp from the resting posture would take (constraints 1-3
            counted from its digits, the arm still from the start), with re-choice again unless
            the first round's went through the whole pool and took fewer than this many
            hands (each acceptable stored hand then taken, or within the spacing of one
            taken); in [0, 100]; 0 is the article's hand-then-arm order with no return to
            the hand.
        goal_obstacle_clearance: distance the body keeps at the goal from the obstacles [m],
            in [0, 0.02], where it exceeds ``goal_clearance`` (constraint 4): the digits
            close from the goal and the servos settle there, and a digit that closes onto an
            obstacle presses the hand into the object; 0 keeps ``goal_clearance`` alone (the
            article's one clearance).
        via_descent: once a clear via is found, cut its joints' offsets from the start
            (to zero or by half, whole lattice steps) while the movement stays clear and the
            back-and-forth gets cheaper (:func:`~prehension.via_descent.cheapen_via`): the
            cheaper clear postures that the article's evaluation of every posture of each
            shell would rank first, and that the sampled shells (``via_shell_budget``) miss.
            ``False`` keeps the sampled via (the physical preset).
        via_exchange: with ``via_descent``, the descent also trades offsets between joints:
            a cut of one joint group combined with a one-step move of another, taken when the
            movement stays clear and the back-and-forth gets cheaper (the full shells hold
            these postures too; cuts alone stop below the sampled via).  No effect without
            ``via_descent``; off in both presets (it costs the article preset's runs about a
            third more time), the readings row ``via-exchange`` switches it on.
    """

    grain: float = 0.01
    deadline: int = 15
    memory: int = 200
    instructed_time: float | None = 100.0
    expense: tuple[float, ...] = DEFAULT_EXPENSE
    seconds_per_unit: float = SECONDS_PER_UNIT
    shell_budget: int = 1024
    via_shell_budget: int = 64
    coupled: bool = False
    aperture_margin: tuple[float, float] = (0.001, 0.004)
    grasp_tolerance: float = 0.002
    refine: bool = True
    via_moments: int | None = None
    via_rounds: int = 6
    goal_retries: int = 4
    goal_clearance: float = 0.0005
    via_grain: float | None = 0.03
    hand_rounds: int = 4
    rank_aperture: bool = False
    rank_grasp_point: bool = False
    grip_clearance: float = 0.008
    via_approach: bool = True
    via_repelled: bool = True
    via_digits: bool = True
    moment_clearance: float = 0.005
    moment_halvings: int = 3
    min_moments: int = MIN_MOMENTS
    cascade_segments: int = 3
    goal_object_clear: bool = True
    via_until_clear: bool = False
    via_passes: int = 1
    shell_in_range: bool = False
    hand_retries: int = 6
    goal_obstacle_clearance: float = 0.003
    via_descent: bool = False
    via_exchange: bool = False

    def __post_init__(self) -> None:
        # At most 10,000 lattice steps a joint: finer lattices only cost memory and time.
        v.in_range("grain", self.grain, 1e-4, 0.5)
        if isinstance(self.deadline, (int, np.integer)) and self.deadline > self.g >= 0:
            raise v.InvalidInputError(
                "deadline",
                f"must be in [0, {self.g}] (g = round(1 / grain) for grain {self.grain}: a "
                f"grain of at most {1.0 / (self.deadline - 0.5):.4g} allows it), "
                f"got {self.deadline}",
            )
        v.integer("deadline", self.deadline, 0, self.g)
        v.integer("memory", self.memory, 1, 100_000)
        if self.instructed_time is not None:
            v.in_range(
                "instructed_time", self.instructed_time, 0.0, 1e6, unit="time units", low_open=True
            )
        k = v.vector("expense", self.expense, len(JOINT_NAMES))
        for i, x in enumerate(k):
            v.in_range(f"expense[{i}] ({JOINT_NAMES[i]})", x, 0.0, 100.0, low_open=True)
        object.__setattr__(self, "expense", tuple(float(x) for x in k))
        v.positive("seconds_per_unit", self.seconds_per_unit, unit="s")
        v.integer("shell_budget", self.shell_budget, 1, 10_000_000)
        v.integer("via_shell_budget", self.via_shell_budget, 1, 10_000_000)
        lo, hi = (float(x) for x in v.vector("aperture_margin", self.aperture_margin, 2))
        if not 0.0 <= lo <= hi <= 0.05:
            raise v.InvalidInputError(
                "aperture_margin", f"must satisfy 0 <= low <= high <= 0.05 m, got ({lo}, {hi})"
            )
        v.in_range("grasp_tolerance", self.grasp_tolerance, 0.0, 0.05, unit="m")
        v.integer("via_rounds", self.via_rounds, 1, 1000)
        v.integer("hand_rounds", self.hand_rounds, 1, 1000)
        v.integer("goal_retries", self.goal_retries, 0, 100)
        v.in_range("goal_clearance", self.goal_clearance, -0.005, 0.01, unit="m")
        if self.via_moments is not None:
            v.integer("via_moments", self.via_moments, 1, 100_000)
        if self.via_grain is not None:
            v.in_range("via_grain", self.via_grain, 0.0, 0.5, low_open=True)
        for name in (
            "refine",
            "coupled",
            "rank_aperture",
            "rank_grasp_point",
            "via_approach",
            "via_repelled",
            "via_digits",
            "goal_object_clear",
            "via_until_clear",
            "shell_in_range",
            "via_descent",
            "via_exchange",
        ):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise v.InvalidInputError(
                    name, f"must be True or False, got {getattr(self, name)!r}"
                )
        v.in_range("grip_clearance", self.grip_clearance, 0.0, 0.011, unit="m")
        v.in_range("moment_clearance", self.moment_clearance, 0.0, 0.05, unit="m")
        v.integer("moment_halvings", self.moment_halvings, 0, 10)
        v.integer("min_moments", self.min_moments, 1, 100_000)
        v.integer("cascade_segments", self.cascade_segments, 1, 10)
        v.integer("hand_retries", self.hand_retries, 0, 100)
        v.integer("via_passes", self.via_passes, 1, 1000)
        v.in_range("goal_obstacle_clearance", self.goal_obstacle_clearance, 0.0, 0.02, unit="m")

    @classmethod
    def physical(cls, **overrides: object) -> PlannerParams:
        """The physical preset (the default): the article plus the extensions that make grasps
        hold in MuJoCo, each one documented parameter away (see ``docs/model.md``)."""
        return cls(**overrides)  # type: ignore[arg-type]

    @classmethod
    def article(cls, **overrides: object) -> PlannerParams:
        """The article's algorithm as written (Rosenbaum et al. 2001): one lattice for goal
        and via, goals on the lattice, one diffusion per subproblem, no goal re-choice.

        ``overrides`` replace single fields, so that each extension can be switched back on.
        """
        fields: dict[str, object] = dict(ARTICLE_SETTINGS)
        fields.update(overrides)
        return cls(**fields)  # type: ignore[arg-type]

    @property
    def g(self) -> int:
        """Number of subdivisions of each joint's range."""
        return max(1, int(round(1.0 / self.grain)))

    @property
    def via_lattice(self) -> float:
        """The via search's lattice step as a fraction of each joint's range."""
        return self.grain if self.via_grain is None else max(self.grain, self.via_grain)
