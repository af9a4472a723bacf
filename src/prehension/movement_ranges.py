"""The joint ranges along a compound movement (eq. 16): whether every moment of the movement
through a via posture lies within the joint ranges, and how far past them it would carry the
body.

The compound movement is not a convex combination of its start, goal and via, so it can
leave a range that all three respect.  Each moment's angle is the main part's plus the via's
offset from the start times the moment's via weight (sin^3 >= 0); bounds from the main
part's extremes and the largest weight settle most vias without computing their moments.
:class:`prehension.movement_check.MovementClear` holds one :class:`RangeBound` per movement.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: Moments per block of the blockwise range bound (:meth:`RangeBound.blockwise_inside`).
RANGE_BLOCK = 5

#: How far past a limit a bound may carry a joint and still count as within it [rad]: less
#: than the moments' own 1e-9 tolerance by more than rounding.
_SURE = 1e-9 - 1e-12


class RangeBound:
    """Joint-range verdicts for the movements from one start to one goal through any via.

    Args:
        main_part: the main movement's posture at each moment [rad], shape (g, 9).
        weights: each moment's via weight (eq. 16's bump, every one >= 0), shape (g,).
        lower, upper: the joint ranges [rad], shape (9,) each.
        reach: each joint's distal reach [m], shape (9,): how far a turn of one radian can
            carry the body.
    """

    def __init__(
        self,
        main_part: NDArray[np.float64],
        weights: NDArray[np.float64],
        lower: NDArray[np.float64],
        upper: NDArray[np.float64],
        reach: NDArray[np.float64],
    ) -> None:
        self.lower, self.upper, self.reach = lower, upper, reach
        self.weights = weights
        moments = len(main_part)
        self.main_columns = np.ascontiguousarray(main_part.T)  # (9, g)
        self.main_high = main_part.max(axis=0)
        self.main_low = main_part.min(axis=0)
        self.bump_high = float(weights.max())
        # The same bound block by block (:data:`RANGE_BLOCK` moments each): each block's
        # extremes of the main part and its largest via weight.
        # (The moments padded to whole blocks with copies of the last: the same extremes.)
        blocks = -(-moments // RANGE_BLOCK)
        pad = np.r_[np.arange(moments), np.full(blocks * RANGE_BLOCK - moments, moments - 1)]
        main = main_part[pad].reshape(blocks, RANGE_BLOCK, -1)
        # (By joint: (9, blocks) each; the weights (blocks,).)
        self.block_high = np.ascontiguousarray(main.max(axis=1).T)
        self.block_low = np.ascontiguousarray(main.min(axis=1).T)
        self.block_bump = weights[pad].reshape(blocks, RANGE_BLOCK).max(axis=1)
        # (Each joint's extremes and limits as Python floats, for one via: :meth:`outside`.)
        self._joints = tuple(
            zip(
                range(len(lower)),
                self.main_high.tolist(),
                self.main_low.tolist(),
                np.asarray(upper, dtype=np.float64).tolist(),
                np.asarray(lower, dtype=np.float64).tolist(),
            )
        )

    def batch(
        self, offset: NDArray[np.float64]
    ) -> tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.float64]]:
        """:meth:`outside`'s work for every via offset (vias less the start, (n, 9)) at once,
        row by row the same numbers: whether the bound keeps the movement within the ranges
        for certain (n,); for the rest, their row in the third array (else -1), (n,); and how
        far each joint's moments pass its limits at most [rad], (rows, 9) (:meth:`beyond`)."""
        high = self.main_high + np.maximum(offset, 0.0) * self.bump_high
        low = self.main_low + np.minimum(offset, 0.0) * self.bump_high
        inside = np.asarray(
            np.maximum((high - self.upper).max(axis=1), (self.lower - low).max(axis=1)) <= _SURE
        )
        unsure = np.flatnonzero(~inside)
        if len(unsure):
            # The same bound block by block for those the first leaves unsure.
            sure = self.blockwise_inside(offset[unsure])
            inside[unsure[sure]] = True
            unsure = unsure[~sure]
        rows = np.full(len(offset), -1, dtype=np.int64)
        rows[unsure] = np.arange(len(unsure))
        return inside, rows, self.beyond(offset[unsure])

    def beyond(self, offset: NDArray[np.float64]) -> NDArray[np.float64]:
        """How far each joint's moments pass its limits at most [rad] for the movements with
        via offsets ``offset`` (vias less the start, (n, 9)), (n, 9): exactly (the largest
        over the moments, bit for bit) for each joint that the bound over all moments lets
        pass a limit, and that bound (<= 0) for the rest.

        Only how far past a limit counts (:meth:`carried` takes the positive part; an answer
        is 0 unless some joint passes by more than 1e-9 rad), so a joint held within its
        range by the bound adds nothing either way; the moments are computed only for the
        others.  Each joint's largest excursion above its upper limit is its largest angle
        less the limit (rounding is monotonic), and so below.
        """
        pos, neg = np.maximum(offset, 0.0), np.minimum(offset, 0.0)
        beyond = np.maximum(
            self.main_high + pos * self.bump_high - self.upper,
            self.lower - (self.main_low + neg * self.bump_high),
        )
        rows, joints = np.nonzero(beyond > 0.0)
        main = self.main_columns
        for begin in range(0, len(rows), 1024):  # (the moments of 1024 joints at a time)
            r, j = rows[begin : begin + 1024], joints[begin : begin + 1024]
            angles = main[j] + offset[r, j][:, None] * self.weights
            beyond[r, j] = np.maximum(
                angles.max(axis=1) - self.upper[j], self.lower[j] - angles.min(axis=1)
            )
        return beyond

    def blockwise_inside(self, offset: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether the movements with via offsets ``offset`` (vias less the start, (n, 9))
        stay within the joint ranges for certain, by the range bound taken block by block
        (:data:`RANGE_BLOCK` moments), (n,).

        Tighter than the bound over all moments at once (the main part's extremes and the
        via weight's peak fall at different moments), and as safe: within a block each
        moment's angle, main part plus offset times weight, rounds to no more than the
        block's largest main part plus the offset's positive part times the block's largest
        weight (every weight is >= 0, and rounding is monotonic), nor less than the
        counterpart below; so a movement it keeps clear of the limits by more than rounding
        has every moment within them, as the moments themselves would show.  Each block's
        bound is no looser than the one over all moments, so only the joints that one leaves
        unsure are taken block by block.
        """
        pos, neg = np.maximum(offset, 0.0), np.minimum(offset, 0.0)
        loose = np.maximum(
            self.main_high + pos * self.bump_high - self.upper,
            self.lower - (self.main_low + neg * self.bump_high),
        )
        rows, joints = np.nonzero(loose > _SURE)
        bump = self.block_bump
        high = (self.block_high[joints] + pos[rows, joints][:, None] * bump).max(axis=1)
        low = (self.block_low[joints] + neg[rows, joints][:, None] * bump).min(axis=1)
        unsure = np.maximum(high - self.upper[joints], self.lower[joints] - low) > _SURE
        inside = np.ones(len(offset), dtype=bool)
        inside[rows[unsure]] = False
        return inside

    def outside(self, offset: NDArray[np.float64]) -> float:
        """0 when every moment of the movement with via offset ``offset`` (the via less the
        start, (9,)) lies within the joint ranges, else 1 mm plus how far past a limit the
        body would be carried [m]."""
        # Within the ranges for certain when each joint's extremes over the moments, bounded
        # from the main part's extremes and the largest via weight, keep clear of the limits
        # by more than rounding, over all moments or block by block; only otherwise are the
        # moments examined, of the joints that may pass a limit (:meth:`beyond`).
        # (Both bounds joint by joint in Python floats for this one via: elementwise the
        # same numbers as :meth:`batch`'s and :meth:`blockwise_inside`'s arrays.)
        bump = self.bump_high
        values = offset.tolist()
        for (j, main_high, main_low, upper, lower), x in zip(self._joints, values):
            if x != x:  # (not a number: the arrays' way, which carries it along)
                return self._outside_arrays(offset)
            pos, neg = (x, 0.0) if x > 0.0 else (0.0, x)
            if max(main_high + pos * bump - upper, lower - (main_low + neg * bump)) > _SURE:
                # The same bound block by block, for this joint.
                high = float((self.block_high[j] + pos * self.block_bump).max())
                low = float((self.block_low[j] + neg * self.block_bump).min())
                if max(high - upper, lower - low) > _SURE:
                    outside = self.beyond(offset[None, :])[0]
                    return self.carried(outside) if outside.max() > 1e-9 else 0.0
        return 0.0

    def _outside_arrays(self, offset: NDArray[np.float64]) -> float:
        """:meth:`outside` by the arrays of :meth:`blockwise_inside` and :meth:`beyond`."""
        high = self.main_high + np.maximum(offset, 0.0) * self.bump_high
        low = self.main_low + np.minimum(offset, 0.0) * self.bump_high
        if (
            float(np.maximum(high - self.upper, self.lower - low).max()) > _SURE
            and not self.blockwise_inside(offset[None, :])[0]
            and (outside := self.beyond(offset[None, :])[0]).max() > 1e-9
        ):
            return self.carried(outside)
        return 0.0

    def carried(self, outside: NDArray[np.float64]) -> float:
        """1 mm plus how far the body is carried past the limits by joints that pass them by
        ``outside`` [rad], (9,) [m]."""
        return float(0.001 + np.maximum(outside, 0.0) @ self.reach)
