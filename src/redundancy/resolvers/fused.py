"""Limits fused into one per-joint bound function, for the resolvers' hot path.

Evaluating every limit object separately costs a few microseconds each in Python. Here the
known box limits are merged once, at construction, where that is exact:

* position boxes (joint position, cylinder stroke) with the same gain and recovery speed
  merge into their intersection: ``min_b max(g (b - q)/dt, -r) = max(g (min_b b - q)/dt, -r)``;
* constant velocity limits merge into one static box;
* valve limits are evaluated from the shared cylinder levers.

Other box limits (the damper, user limits) are called as they are. Which limit is active is
worked out only when a merged bound is active, from the individual limits.
"""

from __future__ import annotations

import math

from ..limits import (
    BoxLimit,
    CylinderStrokeLimit,
    JointPositionLimit,
    JointVelocityLimit,
    Limit,
    PumpFlowLimit,
    ValveFlowLimit,
)

__all__ = ["FusedLimits"]

_INF = math.inf


class FusedLimits:
    """Merged per-joint velocity bounds and the remaining row limits of one resolver.

    Args:
        limits: The resolver's limits.
        n: Number of joints.
    """

    def __init__(self, limits: list[Limit], n: int) -> None:
        self.n = n
        self.box = [lim for lim in limits if isinstance(lim, BoxLimit)]
        self.rows = [lim for lim in limits if not isinstance(lim, BoxLimit)]
        static_lo, static_hi = [-_INF] * n, [_INF] * n
        boxes: dict[tuple, list[list[float]]] = {}
        self._valves: list[ValveFlowLimit] = []
        self._other: list[BoxLimit] = []
        for lim in self.box:
            if isinstance(lim, JointVelocityLimit):
                static_lo = [max(a, -v) for a, v in zip(static_lo, lim.limit, strict=True)]
                static_hi = [min(a, v) for a, v in zip(static_hi, lim.limit, strict=True)]
            elif isinstance(lim, (JointPositionLimit, CylinderStrokeLimit)):
                key = (lim.gain, lim.recovery)
                box = boxes.setdefault(key, [[-_INF] * n, [_INF] * n])
                box[0] = [max(a, b) for a, b in zip(box[0], lim.lower, strict=True)]
                box[1] = [min(a, b) for a, b in zip(box[1], lim.upper, strict=True)]
            elif isinstance(lim, ValveFlowLimit):
                self._valves.append(lim)
            else:
                self._other.append(lim)
        self.static_lo, self.static_hi = static_lo, static_hi
        self.position_boxes = [
            (tuple(lo), tuple(hi), gain, recovery) for (gain, recovery), (lo, hi) in boxes.items()
        ]
        self._simple3 = (
            n == 3 and len(self.position_boxes) == 1 and len(self._valves) <= 1 and not self._other
        )
        if self._simple3:
            blo, bhi, gain, rec = self.position_boxes[0]
            valve = self._valves[0] if self._valves else None
            flows = (
                [valve.flow / abs(a) if a else _INF for a in valve._area] if valve else [_INF] * 3
            )
            self._plain = (blo, bhi, gain, rec, static_lo, static_hi, valve, flows)
        self.pumps = [lim for lim in self.rows if isinstance(lim, PumpFlowLimit)]
        self.other_rows = [lim for lim in self.rows if not isinstance(lim, PumpFlowLimit)]

    def bounds(self, q: list[float], dt: float) -> tuple[list[float], list[float]]:
        """Merged ``(lo, hi)`` [per joint] at ``q`` for a step ``dt``."""
        if self._simple3:
            return self._bounds3(q, dt)
        lo = list(self.static_lo)
        hi = list(self.static_hi)
        n = self.n
        for blo, bhi, gain, rec in self.position_boxes:
            s = gain / dt
            for i in range(n):
                qi = q[i]
                up = (bhi[i] - qi) * s
                r = rec[i]
                if up < -r:
                    up = -r
                if up < hi[i]:
                    hi[i] = up
                down = (blo[i] - qi) * s
                if down > r:
                    down = r
                if down > lo[i]:
                    lo[i] = down
        for valve in self._valves:
            flow = valve.flow
            for i, (area, lever) in enumerate(zip(valve._area, valve._levers(q), strict=True)):
                m = abs(area * lever)
                if m > 0.0:
                    v = flow / m
                    if v < hi[i]:
                        hi[i] = v
                    if -v > lo[i]:
                        lo[i] = -v
        for lim in self._other:
            a, b = lim._bounds(q, dt)
            lo = [x if x > y else y for x, y in zip(lo, a, strict=True)]
            hi = [x if x < y else y for x, y in zip(hi, b, strict=True)]
        return lo, hi

    def _bounds3(self, q: list[float], dt: float) -> tuple[list[float], list[float]]:
        """:meth:`bounds` unrolled for the standard set: one position box, speed, one valve."""
        blo, bhi, gain, rec, slo, shi, valve, flows = self._plain
        s = gain / dt
        if valve is not None:
            lv = valve._levers(q)
        lo = [0.0, 0.0, 0.0]
        hi = [0.0, 0.0, 0.0]
        for i in (0, 1, 2):
            qi = q[i]
            r = rec[i]
            up = (bhi[i] - qi) * s
            if up < -r:
                up = -r
            down = (blo[i] - qi) * s
            if down > r:
                down = r
            top = shi[i]
            bottom = slo[i]
            if valve is not None:
                m = lv[i]
                if m != 0.0:
                    v = flows[i] / (m if m > 0.0 else -m)
                    if v < top:
                        top = v
                    if -v > bottom:
                        bottom = -v
            hi[i] = up if up < top else top
            lo[i] = down if down > bottom else bottom
        return lo, hi

    def rows_satisfied(self, q: list[float], dt: float, x: list[float], pumps: bool = True) -> bool:
        """Whether ``x`` satisfies every row limit (cheap for the pump budget).

        Args:
            q: Configuration, as a list.
            dt: Step [s].
            x: Joint velocity, as a list.
            pumps: Also check the pump budgets (``False`` when the caller already did).
        """
        if pumps:
            for pump in self.pumps:
                if pump.fraction(q, x) > 1.0:
                    return False
        for lim in self.other_rows:
            G, h = lim._row_lists(q, dt)
            for g, hj in zip(G, h, strict=True):
                if sum(a * b for a, b in zip(g, x, strict=True)) > hj:
                    return False
        return True

    def row_pairs(self, q: list[float], dt: float) -> list[tuple[list[float], float]]:
        """Every row limit's rows as ``(g, h)`` pairs meaning ``g^T qdot <= h``."""
        out: list[tuple[list[float], float]] = []
        for lim in self.rows:
            if type(lim) is PumpFlowLimit and lim.n == 3:  # as PumpFlowLimit._row_lists
                l0, l1, l2 = lim._levers(q)
                out += [([c0 * l0, c1 * l1, c2 * l2], 1.0) for c0, c1, c2 in lim._coef]
                continue
            G, h = lim._row_lists(q, dt)
            out += zip(G, h, strict=True)
        return out

    def row_lists(
        self, q: list[float], dt: float
    ) -> list[tuple[str, list[list[float]], list[float]]]:
        """``(name, G, h)`` of every row limit, as lists."""
        return [(lim.name, *lim._row_lists(q, dt)) for lim in self.rows]

    def per_limit_bounds(
        self, q: list[float], dt: float
    ) -> list[tuple[str, list[float], list[float]]]:
        """``(name, lo, hi)`` of every box limit separately (to tell which one is active)."""
        return [(lim.name, *lim._bounds(q, dt)) for lim in self.box]
