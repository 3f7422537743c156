"""The thesis finding of fig. 6.8 / 6.9, with numbers.

The pseudo-inverse tracks a circle when the joints are unconstrained (fig. 6.8) and breaks down
once the joint limits bite (fig. 6.9: the joints saturate and the tool leaves the circle). The
QP methods track the same circle while staying inside the joint and stroke limits.
"""

from __future__ import annotations

import numpy as np
import pytest

import redundancy as rd
from redundancy.resolvers import make_resolver

ARM = rd.thesis_arm()
CYL = rd.thesis_cylinders()
LO = np.maximum(ARM.lower, CYL.joint_lower)
HI = np.minimum(ARM.upper, CYL.joint_upper)
CENTRE, RADIUS, PERIOD, DT, GAIN = np.array([0.9, 1.2]), 0.35, 8.0, 0.01, 5.0
SETTLE = 100  # steps


def circle(t):
    w = 2 * np.pi / PERIOD
    point = CENTRE + RADIUS * np.array([np.cos(w * t), np.sin(w * t)])
    velocity = RADIUS * w * np.array([-np.sin(w * t), np.cos(w * t)])
    return point, velocity


def track(method, saturate):
    """Closed-loop kinematic tracking (CLIK): xdot = v_ref + K (p_ref - p), exact integration."""
    resolver = make_resolver(method, ARM)
    q = ARM.inverse(circle(0.0)[0], delta=0.2)
    assert ARM.within_limits(q) and np.all(q >= LO) and np.all(q <= HI)
    errors, outside = [], 0
    for t in np.arange(0.0, PERIOD, DT):
        p_ref, v_ref = circle(t)
        e = p_ref - ARM.forward(q)
        errors.append(np.linalg.norm(e))
        q = q + resolver.step(q, v_ref + GAIN * e, DT).qdot * DT
        if saturate:
            q = np.clip(q, LO, HI)  # the joints stop at their limits
        outside += bool(np.any(q < LO - 1e-9) or np.any(q > HI + 1e-9))
    errors = np.array(errors[SETTLE:])
    return float(np.sqrt(np.mean(errors**2))), float(errors.max()), outside


def test_fig_6_8_pinv_tracks_without_constraints():
    rms, peak, outside = track("pinv", saturate=False)
    assert rms < 1e-3 and peak < 1e-3  # sub-millimetre tracking...
    assert outside > 100  # ...only because the joints leave their limits most of the time


def test_fig_6_9_pinv_breaks_down_with_constraints():
    rms, peak, outside = track("pinv", saturate=True)
    assert outside == 0
    assert rms > 0.03 and peak > 0.08  # centimetres off the circle


@pytest.mark.parametrize("method", ["qp-pinv", "qp-dls", "qp-condition"])
def test_qp_methods_track_inside_the_limits(method):
    rms, peak, outside = track(method, saturate=False)
    assert outside == 0  # never leaves the joint or stroke box, without any clamping
    assert rms < 5e-3 and peak < 0.02
    pinv_rms, _, _ = track("pinv", saturate=True)
    assert rms < pinv_rms / 10
