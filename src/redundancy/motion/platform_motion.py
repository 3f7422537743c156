"""Six-DOF platform motion from a sea state through simple response operators.

Each wave component ``i`` (amplitude ``a_i``, phase angle ``theta_i = omega_i t + phi_i``,
direction ``beta_i`` from the platform x axis, deep-water wave number ``k_i``) moves the
platform through first-order response operators (RAOs) with constant gains: the quasi-static
response of a small floater, which follows the surface, tilts with its slope and is pushed
along by the orbital motion (the lab seas span 0.16-2.1 Hz, wavelengths of 60 m down to
0.35 m). Measured from the neutral pose, per component:

============ ========================================================= ====================
coordinate   response                                                   default gain
============ ========================================================= ====================
heave z      ``G_z a cos(theta)``: follows the surface                  ``heave_gain`` 1.0
surge x      ``G_x a cos(beta) sin(theta)``: orbital displacement       ``surge_gain`` 0.5
sway y       ``G_y a sin(beta) sin(theta)``                             ``sway_gain`` 0.5
roll         ``G_r W a k sin(beta) sin(theta)`` = ``G_r W d eta/dy``    ``roll_gain`` 0.5
pitch        ``-G_p W a k cos(beta) sin(theta)`` = ``-G_p W d eta/dx``  ``pitch_gain`` 0.5
yaw          ``G_psi W a k sin(beta) cos(beta) cos(theta)``             ``yaw_gain`` 0.2
============ ========================================================= ====================

(Positive pitch turns the x axis down, so the platform aligns with a surface rising along x
with negative pitch.) ``W = exp(-(k l)^2 / 2)`` is the slope averaged over the floater's
footprint with a Gaussian weight of standard deviation ``l`` (``averaging_length``, default
0.25 m, a footprint of about +-0.5 m): short waves tilt a body less than their slope, and
without it the rotation rates (spectrum ~ ``f`` under an ``f^-5`` tail) would be set by the
band's cut-off. At the peak of the lab seas ``W`` is 0.96-0.99; it does not act on heave,
surge or sway, so the heave RAO is exactly ``heave_gain``.

The motion is a sum of harmonics, so the pose is defined analytically for
every ``t`` and its first and second time derivatives are exact. With the default head sea
(heading 0, cos-2s spreading s = 10) surge, heave and pitch dominate; sway, roll and yaw come
from the directional spread only and are several times smaller; they are out of the arm's
plane and reported separately.

A regular state (``"thesis-regular"``) is the thesis' test motion, a regular heave (sec. 4.2,
the 0.16 Hz wave): its gains other than ``heave_gain`` default to zero; pass e.g.
``surge_gain=0.5, pitch_gain=0.5`` for the full response of a regular wave.

Workspace: the motion is evaluated over ``[0, duration]`` on a grid of 16 samples per period of
the highest component and every leg is kept ``stroke_margin`` inside its stroke. When the sea
state would leave the workspace, the wave-induced motion is scaled down by the largest factor
``scale <= 1`` that fits (found by bisection), ``limited`` is set and ``report`` says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import as_scalar, check_options
from ..errors import InvalidInputError, OutsideWorkspaceError
from ._harmonics import harmonic_sum
from .sea_states import SeaState, sea_state
from .stewart import StewartPlatform
from .waves import WaveComponents, _seed, wave_components

__all__ = ["MotionSamples", "PlatformMotion", "platform_motion"]

_GAINS = {
    "heave_gain": 1.0,
    "surge_gain": 0.5,
    "sway_gain": 0.5,
    "roll_gain": 0.5,
    "pitch_gain": 0.5,
    "yaw_gain": 0.2,
    "averaging_length": 0.25,
}
_REGULAR_ZERO = ("surge_gain", "sway_gain", "roll_gain", "pitch_gain", "yaw_gain")
_WAVE_OPTIONS = ("band", "heading", "n_components", "spreading")
_OPTIONS = (
    tuple(_GAINS)
    + _WAVE_OPTIONS
    + (
        "duration",
        "limit",
        "neutral_height",
        "platform",
        "stroke_margin",
    )
)
_LABELS = ("surge x", "sway y", "heave z", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class MotionSamples:
    """Platform motion sampled at given times.

    Attributes:
        time: ``(N,)`` [s].
        pose: ``(N, 6)`` (x, y, z, roll, pitch, yaw) [m, rad].
        velocity: ``(N, 6)`` time derivative of the pose vector [m/s, rad/s] (Euler-angle rates,
            not the body angular velocity).
        acceleration: ``(N, 6)`` second time derivative of the pose vector [m/s^2, rad/s^2].
    """

    time: np.ndarray
    pose: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    def __len__(self) -> int:
        return int(self.time.shape[0])


class PlatformMotion:
    """Analytic 6-DOF motion of the top platform; build it with :func:`platform_motion`.

    Attributes:
        state: The :class:`SeaState`.
        seed: The random seed of the wave phases.
        components: The :class:`WaveComponents` driving the motion.
        platform: The :class:`StewartPlatform` whose workspace bounds the motion.
        neutral_height: Height of the neutral pose [m]; heave is ``z - neutral_height``.
        gains: The response-operator gains and the slope averaging length [m].
        duration: Horizon over which the workspace was checked [s].
        scale: Factor (<= 1) applied to the wave-induced motion to fit the leg strokes.
        limited: Whether ``scale < 1``.
        stroke_margin: Distance kept from each end of the leg stroke [m].
        stroke_usage: Largest normalised leg excursion ``|L - mid| / (stroke / 2)`` over the
            checked horizon after scaling [-] (1 = a stroke end).
        rms: ``(6,)`` RMS of each pose coordinate about the neutral pose [m, rad] (analytic,
            from the component powers).
        report: Human-readable summary (sea state, scaling, RMS of each coordinate, in-plane
            and out-of-plane separately).
    """

    def __init__(
        self,
        state: SeaState,
        seed: int,
        components: WaveComponents,
        platform: StewartPlatform,
        neutral_height: float,
        gains: dict[str, float],
        duration: float,
        stroke_margin: float,
        limit: bool,
    ) -> None:
        self.state = state
        self.seed = seed
        self.components = components
        self.platform = platform
        self.neutral_height = neutral_height
        self.gains = dict(gains)
        self.duration = duration
        self.stroke_margin = stroke_margin
        self._neutral = np.array([0.0, 0.0, neutral_height, 0.0, 0.0, 0.0])
        self._omega = components.omega
        self._phase = components.phases
        self._unit_cos, self._unit_sin = self._response(components, gains)
        grid = self._check_grid()
        self.scale, self._usage_unscaled, self.stroke_usage = self._fit(grid, limit)
        self._set_scale(self.scale)
        self.limited = self.scale < 1.0
        self.rms = np.sqrt(0.5 * np.sum(self._cos_pose**2 + self._sin_pose**2, axis=0))
        self.report = self._report()

    # ------------------------------------------------------------------ model

    @staticmethod
    def _response(
        components: WaveComponents, gains: dict[str, float]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Cosine and sine coefficients ``(M, 6)`` of the unscaled pose deviation."""
        a = components.amplitudes
        k = components.wavenumbers
        ak = a * k * np.exp(-0.5 * (k * gains["averaging_length"]) ** 2)
        cb, sb = np.cos(components.directions), np.sin(components.directions)
        m = a.shape[0]
        cos_coef = np.zeros((m, 6))
        sin_coef = np.zeros((m, 6))
        sin_coef[:, 0] = gains["surge_gain"] * a * cb
        sin_coef[:, 1] = gains["sway_gain"] * a * sb
        cos_coef[:, 2] = gains["heave_gain"] * a
        sin_coef[:, 3] = gains["roll_gain"] * ak * sb
        sin_coef[:, 4] = -gains["pitch_gain"] * ak * cb
        cos_coef[:, 5] = gains["yaw_gain"] * ak * sb * cb
        return cos_coef, sin_coef

    def _set_scale(self, scale: float) -> None:
        c, s, w = scale * self._unit_cos, scale * self._unit_sin, self._omega[:, None]
        # columns: pose, velocity, acceleration (d/dt of C cos + S sin = S w cos - C w sin)
        self._cos_all = np.concatenate([c, s * w, -c * w**2], axis=1)
        self._sin_all = np.concatenate([s, -c * w, -s * w**2], axis=1)
        self._cos_pose, self._sin_pose = c, s

    def _sample_pose(self, t: np.ndarray) -> np.ndarray:
        return self._neutral + harmonic_sum(
            t, self._omega, self._phase, self._cos_pose, self._sin_pose
        )

    def _excursion(self, poses: np.ndarray) -> np.ndarray:
        """Per-pose largest leg excursion from mid-stroke ``max |L - mid|`` [m]."""
        sp = self.platform
        mid = 0.5 * (sp.min_length + sp.max_length)
        return np.max(np.abs(sp._lengths(poses) - mid), axis=1)

    def _usage(self, poses: np.ndarray) -> np.ndarray:
        """Per-pose largest leg excursion relative to the margin-shrunk half stroke [-]."""
        return self._excursion(poses) / (0.5 * self.platform.stroke - self.stroke_margin)

    def _check_grid(self) -> np.ndarray:
        if len(self.components) == 0 or self.duration == 0.0:
            return np.zeros(0)
        step = 1.0 / (16.0 * float(self.components.frequencies.max()))
        count = int(math.ceil(self.duration / step)) + 1
        return np.linspace(0.0, self.duration, count)

    def _fit(self, grid: np.ndarray, limit: bool) -> tuple[float, float, float]:
        """Largest scale in (0, 1] keeping every checked pose inside the shrunk stroke.

        Returns:
            The scale, and the largest leg excursion relative to the half stroke of the
            unscaled and of the scaled motion [-].
        """
        half = 0.5 * self.platform.stroke
        if grid.size == 0:
            worst = float(self._excursion(self._neutral[None, :])[0]) / half
            return 1.0, worst, worst
        deviation = harmonic_sum(grid, self._omega, self._phase, self._unit_cos, self._unit_sin)
        excursion = self._excursion(self._neutral + deviation)
        usage = excursion / (half - self.stroke_margin)
        worst = float(excursion.max()) / half
        if usage.max() <= 1.0:
            return 1.0, worst, worst
        if not limit:
            row = int(np.argmax(usage))
            raise OutsideWorkspaceError(
                self._neutral + deviation[row],
                f"sea state {self.state.name!r} (seed {self.seed}) needs {worst:.3f} of the leg "
                f"half-stroke (t = {grid[row]:.3f} s), more than the {self.stroke_margin} m "
                "margin allows; pass limit=True to scale it down",
            )
        # bisection on the poses that are closest to a limit, then a full re-check; a pose
        # that fails the re-check joins the candidates and the bisection restarts below it
        candidates = np.argsort(usage)[-4096:]
        low, high = 0.0, 1.0
        while True:
            sub = deviation[candidates]
            for _ in range(48):
                mid = 0.5 * (low + high)
                if self._usage(self._neutral + mid * sub).max() <= 1.0:
                    low = mid
                else:
                    high = mid
            full = self._usage(self._neutral + low * deviation)
            if full.max() <= 1.0:
                return low, worst, float(full.max()) * (half - self.stroke_margin) / half
            candidates = np.union1d(candidates, np.flatnonzero(full > 1.0))
            low, high = 0.0, low

    def _report(self) -> str:
        state = self.state
        if state.kind == "jonswap":
            what = f"JONSWAP Hs {state.hs:.3f} m, Tp {state.tp:.3f} s, gamma {state.gamma}"
        elif state.kind == "regular":
            what = f"regular wave {state.frequency:.4g} Hz, amplitude {state.amplitude:.3f} m"
        else:
            what = "still water"
        count = len(self.components)
        lines = [f"sea state {state.name!r}: {what}; seed {self.seed}, {count} components"]
        if self.limited:
            lines.append(
                f"LIMITED: wave motion scaled by {self.scale:.4f} to keep the legs "
                f"{self.stroke_margin * 1000:.0f} mm inside their stroke over {self.duration:g} s "
                f"(unscaled it needed {self._usage_unscaled:.3f} of the half-stroke; now "
                f"{self.stroke_usage:.3f})"
            )
        else:
            lines.append(
                f"inside the leg strokes over {self.duration:g} s without scaling "
                f"(largest excursion {self.stroke_usage:.3f} of the half-stroke)"
            )
        rms = self.rms
        deg = np.degrees(rms)
        lines.append(
            f"in-plane RMS: surge {rms[0]:.4f} m, heave {rms[2]:.4f} m, pitch {deg[4]:.3f} deg"
        )
        lines.append(
            f"out-of-plane RMS: sway {rms[1]:.4f} m, roll {deg[3]:.3f} deg, yaw {deg[5]:.3f} deg"
        )
        return "\n".join(lines)

    # ------------------------------------------------------------------ public

    def __repr__(self) -> str:
        return (
            f"PlatformMotion(state={self.state.name!r}, seed={self.seed}, "
            f"components={len(self.components)}, scale={self.scale:.4f}, limited={self.limited})"
        )

    def sample(self, t: object) -> MotionSamples:
        """Pose, velocity and acceleration at the times ``t`` (analytic).

        The motion is defined for every ``t``; the leg strokes were checked on
        ``[0, duration]``. Evenly spaced times take a fast path (see ``_harmonics``).

        Args:
            t: ``(N,)`` times [s] (a scalar gives ``N = 1``), finite.

        Returns:
            :class:`MotionSamples` with ``(N, 6)`` arrays.

        Raises:
            InvalidInputError: Non-finite times or more than one dimension.
        """
        times = _time_array(t)
        values = harmonic_sum(times, self._omega, self._phase, self._cos_all, self._sin_all)
        pose = values[:, 0:6] + self._neutral
        velocity = np.ascontiguousarray(values[:, 6:12])
        return MotionSamples(times, pose, velocity, np.ascontiguousarray(values[:, 12:18]))

    def __call__(self, t: object) -> MotionSamples:
        """Same as :meth:`sample`, so the motion can be passed wherever a base callable is taken."""
        return self.sample(t)

    def heave(self, t: object) -> np.ndarray:
        """Heave ``z - neutral_height`` [m] at the times ``t``."""
        times = _time_array(t)
        return self._sample_pose(times)[:, 2] - self.neutral_height


def _time_array(t: object) -> np.ndarray:
    try:
        times = np.atleast_1d(np.asarray(t, dtype=float))
    except (TypeError, ValueError):
        raise InvalidInputError("t", f"cannot be read as a float array: {t!r}") from None
    if times.ndim != 1:
        raise InvalidInputError("t", f"expected a 1-D array, got shape {times.shape}")
    if not np.all(np.isfinite(times)):
        raise InvalidInputError("t", "has non-finite entries")
    return times


def platform_motion(state: str | SeaState, seed: int = 0, **options: object) -> PlatformMotion:
    """Platform motion of a sea state, kept inside the Stewart platform's leg strokes.

    Args:
        state: A :class:`SeaState` or a name of :data:`SEA_STATES`.
        seed: Non-negative integer seed of the wave phases and directions.
        **options: Response gains ``heave_gain`` (1.0), ``surge_gain`` (0.5), ``sway_gain``
            (0.5), ``roll_gain`` (0.5), ``pitch_gain`` (0.5), ``yaw_gain`` (0.2) [-] (for a
            regular state all but ``heave_gain`` default to 0) and the slope
            ``averaging_length`` [m] (0.25); wave
            options of :func:`wave_components` (``n_components``, ``band``, ``heading``,
            ``spreading``); ``platform`` (default ``StewartPlatform.thesis()``);
            ``neutral_height`` [m] (default the platform's); ``duration`` [s] of the workspace
            check (default 3600); ``stroke_margin`` [m] kept from each stroke end (default
            0.01); ``limit`` (default True: scale an oversized sea down; False: raise).

    Returns:
        The :class:`PlatformMotion`.

    Raises:
        UnknownChoiceError: Unknown sea-state name.
        UnknownOptionError: Unknown keyword.
        InvalidInputError: Bad option values.
        OutsideWorkspaceError: ``limit=False`` and the sea leaves the workspace, or the neutral
            pose itself is outside it.
    """
    check_options("platform_motion", options, _OPTIONS)
    state = sea_state(state)
    seed = _seed(seed)
    gains = {}
    for name, default in _GAINS.items():
        if state.kind == "regular" and name in _REGULAR_ZERO:
            default = 0.0  # a regular state is the thesis' pure-heave test motion
        gains[name] = as_scalar(name, options.get(name, default), nonnegative=True)
    platform = options.get("platform")
    if platform is None:
        platform = StewartPlatform.thesis()
    elif not isinstance(platform, StewartPlatform):
        raise InvalidInputError(
            "platform", f"expected a StewartPlatform, got {type(platform).__name__}"
        )
    neutral_height = as_scalar(
        "neutral_height", options.get("neutral_height", platform.neutral_height), positive=True
    )
    duration = as_scalar("duration", options.get("duration", 3600.0), nonnegative=True)
    margin = as_scalar("stroke_margin", options.get("stroke_margin", 0.01), nonnegative=True)
    if margin >= 0.5 * platform.stroke:
        raise InvalidInputError("stroke_margin", f"must be below half the stroke, got {margin}")
    limit = options.get("limit", True)
    if not isinstance(limit, (bool, np.bool_)):
        raise InvalidInputError("limit", f"expected a bool, got {limit!r}")
    neutral = np.array([0.0, 0.0, neutral_height, 0.0, 0.0, 0.0])
    if not platform.in_workspace(neutral, margin=margin):
        raise OutsideWorkspaceError(neutral, "the neutral pose is outside the leg strokes")
    wave_options = {k: options[k] for k in _WAVE_OPTIONS if k in options}
    components = wave_components(state, seed, **wave_options)
    return PlatformMotion(
        state, seed, components, platform, neutral_height, gains, duration, margin, bool(limit)
    )
