"""Named sea states at the laboratory scale of the thesis rig.

The irregular states are North Sea states scaled 1:10 by Froude similarity (lengths / 10, times
/ sqrt(10)); see :func:`redundancy.motion.froude_scale`.

=============== ============================ ==============================
name            full scale                   lab scale (this module)
=============== ============================ ==============================
calm            Hs 1.0 m, Tp 6 s             Hs 0.10 m, Tp 1.90 s, JONSWAP
moderate        Hs 2.0 m, Tp 7 s             Hs 0.20 m, Tp 2.21 s, JONSWAP
rough           Hs 2.5 m, Tp 8 s             Hs 0.25 m, Tp 2.53 s, JONSWAP
thesis-regular  regular heave of sec. 4.2    0.16 Hz, amplitude 0.15 m
still           no wave                      the platform at rest
=============== ============================ ==============================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .._validation import as_scalar, check_choice

__all__ = ["SEA_STATES", "SeaState", "sea_state"]

KINDS = ("jonswap", "regular", "still")


@dataclass(frozen=True)
class SeaState:
    """A sea state: an irregular JONSWAP sea, a regular wave, or still water.

    Attributes:
        name: Short name, e.g. ``"moderate"``.
        kind: ``"jonswap"``, ``"regular"`` or ``"still"``.
        hs: Significant wave height ``4 sqrt(m0)`` [m]. For a regular wave of amplitude ``a``
            this is ``2 sqrt(2) a`` (same spectral definition); zero for still water.
        tp: Peak period [s]; ``1 / frequency`` for a regular wave; zero for still water.
        gamma: JONSWAP peak-enhancement factor [-] (3.3 is the North Sea mean).
        amplitude: Amplitude of a regular wave [m].
        frequency: Frequency of a regular wave [Hz].
    """

    name: str
    kind: str
    hs: float = 0.0
    tp: float = 0.0
    gamma: float = 3.3
    amplitude: float = 0.0
    frequency: float = 0.0

    def __post_init__(self) -> None:
        check_choice("sea state kind", self.kind, KINDS)
        as_scalar("gamma", self.gamma, low=1.0)
        if self.kind == "jonswap":
            as_scalar("hs", self.hs, nonnegative=True)
            as_scalar("tp", self.tp, positive=True)
        elif self.kind == "regular":
            amplitude = as_scalar("amplitude", self.amplitude, nonnegative=True)
            frequency = as_scalar("frequency", self.frequency, positive=True)
            object.__setattr__(self, "hs", 2.0 * math.sqrt(2.0) * amplitude)
            object.__setattr__(self, "tp", 1.0 / frequency)
        else:
            object.__setattr__(self, "hs", 0.0)
            object.__setattr__(self, "tp", 0.0)
            object.__setattr__(self, "amplitude", 0.0)
            object.__setattr__(self, "frequency", 0.0)

    @property
    def peak_frequency(self) -> float:
        """Peak (or regular-wave) frequency [Hz]; zero for still water."""
        return 0.0 if self.kind == "still" else 1.0 / self.tp


SEA_STATES: dict[str, SeaState] = {
    "calm": SeaState("calm", "jonswap", hs=0.10, tp=1.90),
    "moderate": SeaState("moderate", "jonswap", hs=0.20, tp=2.21),
    "rough": SeaState("rough", "jonswap", hs=0.25, tp=2.53),
    "thesis-regular": SeaState("thesis-regular", "regular", amplitude=0.15, frequency=0.16),
    "still": SeaState("still", "still"),
}
"""The lab-scale sea states of the project, by name."""

FULL_SCALE: dict[str, tuple[float, float]] = {
    "calm": (1.0, 6.0),
    "moderate": (2.0, 7.0),
    "rough": (2.5, 8.0),
}
"""Full-scale (Hs [m], Tp [s]) of the irregular states before 1:10 Froude scaling."""


def sea_state(name: str | SeaState) -> SeaState:
    """Return the named sea state (a :class:`SeaState` is passed through).

    Raises:
        UnknownChoiceError: ``name`` is not one of :data:`SEA_STATES`.
    """
    if isinstance(name, SeaState):
        return name
    return SEA_STATES[check_choice("sea state", name, SEA_STATES)]
