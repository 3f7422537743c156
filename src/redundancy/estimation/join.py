r"""Joining a forecast to the estimate reported now.

A forecast whose source (a wave model, a predictor on a coarser grid) has its own value now
that differs from the estimate a controller is given starts off that estimate, and a
controller that differentiates its preview reads the step as a rate of offset / dt. The
position offset ``e`` and the rate offset ``v`` are added to the forecast as

.. math:: e \left(1 + \frac{\tau}{T}\right) e^{-\tau / T} + v \, \tau \, e^{-\tau / T}

over the lead ``tau``: at lead 0 the forecast takes the reported position and rate, and beyond
a few ``T`` it is the source's own. Used by
:meth:`redundancy.estimation.mru.MotionReferenceUnit.forecast` and the ``platform`` sensing
source's predictor.
"""

from __future__ import annotations

import numpy as np

__all__ = ["join_profiles"]


def join_profiles(steps: int, dt: float, time_constant: float) -> tuple[np.ndarray, np.ndarray]:
    """Weights of the position and rate offsets at leads ``dt .. steps dt``.

    Args:
        steps: Number of forecast steps.
        dt: Step [s].
        time_constant: ``T`` [s], the time over which the join fades.

    Returns:
        ``(position, velocity)``, each ``(steps,)``: ``(1 + tau / T) e^{-tau / T}`` [-] and
        ``tau e^{-tau / T}`` [s].
    """
    tau = np.arange(1, steps + 1) * (dt / time_constant)
    fade = np.exp(-tau)
    return (1.0 + tau) * fade, tau * time_constant * fade
