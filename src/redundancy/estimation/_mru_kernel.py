r"""The per-sample arithmetic of :class:`~redundancy.estimation.mru.MotionReferenceUnit`.

Plain loops over small numpy arrays, compiled by numba when it is installed
(:mod:`redundancy._jit`); the same source runs in pure Python without it. :mod:`.mru` owns the
models, the adaptation and the public interface; this module only advances the state by one
sample (:func:`step`) or by a block of samples (:func:`advance`).

Layout. ``C = 5`` wave channels (:data:`HEAVE`, :data:`SURGE`, :data:`SWAY`, :data:`YAW`,
:data:`PITCH`), each a Kalman filter on ``S = 14`` states whose transition is block diagonal
in seven ``2 x 2`` blocks: six for the rational wave model (one complex pole pair each), one for
the channel's extra states (a bias; or the tilt error and the gyro-bias error of the surge and
sway channels, ``[[1, -dt], [0, 1]]``). Unused states have zero transition and noise. Arrays:

* ``att`` (:data:`ATT_SIZE`,): quaternion body -> nominal frame, gyro bias, last rate, counters.
* ``x (C, S)``, ``p (C, S, S)``, ``phi (C, 6, 2, 2)``, ``q (C, S, S)``, ``h (C, S)``,
  ``r (C,)``, ``rows (C, 2, S)`` (position and velocity output rows).
* ``stats (C + 1, 4)``: exponential averages for the adaptation; row ``C``: the line tracker's
  agreement with the heave channel (columns 0, 1) and the mean of its normalised innovations
  (over ``P_NIS_ALPHA``'s memory) with their count (columns 2, 3), since the agreement's reset.
* ``bank (K, 3)`` coefficients, ``bank_state (K, 2)``, ``bank_power (K,)``: a constant-Q
  resonator bank on the vertical acceleration, for acquiring the wave frequency from scratch.
* ``line_x (4,)``, ``line_p (4, 4)``: the line tracker (an extended Kalman filter on
  ``(u1, u2, b, omega)``, heave ``u1`` rotating at ``omega``) used for regular waves.
* ``ring (3, M)``, ``beta (M,)``: the fixed-lag smoother's history (prior heave, normalised
  innovation, lever-arm term) and weights.
* ``par``: scalar parameters (indices ``P_*``); ``out``: the sample's outputs (``O_*``).
"""

from __future__ import annotations

import math

from .._jit import njit

HEAVE, SURGE, SWAY, YAW, PITCH = 0, 1, 2, 3, 4
CHANNELS = 5
STATES = 14
BLOCKS = 7
WAVE = 12  # wave-model states (six pole pairs: five of the JONSWAP fit, one anti-alias pair)
EXTRA = 12  # first extra state

# att layout
A_Q = 0  # 4: quaternion (w, x, y, z), body -> nominal frame
A_BG = 4  # 3: gyro bias estimate [rad/s]
A_W = 7  # 3: last bias-corrected rate [rad/s]
A_INIT = 10  # 1 once the attitude has been initialised
A_COUNT = 11  # samples seen
A_SINCE = 12  # samples since the last statistics sample
A_NSTAT = 13  # statistics samples taken
A_PSIM = 14  # heading of the level frame M [rad]
A_BX = 15  # 2: last two inputs of the resonator bank
A_RING = 17  # ring-buffer write position
A_GYRO_OK = 18  # 1 if a gyro sample was ever valid
A_NLINE = 19  # statistics samples of the line tracker's agreement since its reset
A_QG = 20  # 4: the Wiener filters' levelling quaternion (gyro-propagated, slowly pulled to A_Q)
ATT_SIZE = 24

# par layout
P_DT = 0
P_G = 1
P_STRIDE = 2
P_ALPHA = 3
P_LAG = 4
P_LINE_MODE = 5
P_LINE_ON = 6
P_LEVER = 7  # 3
P_BANK_ALPHA = 10
P_LINE_QU = 11
P_LINE_QB = 12
P_LINE_QW = 13
P_LINE_R = 14
P_FIR_ON = 15
P_LEVEL_PULL = 16  # dt / time constant of the levelling quaternion's pull to the attitude
P_NIS_ALPHA = 17  # dt / memory of the line tracker's mean normalised innovation
P_HLINE_ON = 18  # 1 when surge and sway come from lines at the heave line's frequency
P_HLINE = 19  # 4: (alpha, beta) of surge, then of sway: their phasor = (alpha + i beta) z_heave
PAR_SIZE = 23

# out layout
O_ROLL = 0
O_PITCH = 1
O_YAW = 2
O_YAW_RATE = 3
O_HEAVE = 4
O_SURGE = 5
O_SWAY = 6
O_HEAVE_RATE = 7
O_SURGE_RATE = 8
O_SWAY_RATE = 9
O_DELAYED = 10
O_BRIDGED = 11
O_LINE = 12
O_BIAS_GX = 13
O_BIAS_GY = 14
O_BIAS_GZ = 15
O_BIAS_AZ = 16
O_HEAVE_BB = 17
O_HEAVE_LINE = 18
O_LEVER_Z = 19
OUT_SIZE = 20

# fpar layout (per FIR channel)
F_BLOCK = 0
F_HEAD = 1
F_TAIL = 2
F_POS = 3
F_COUNT = 4
F_STARTED = 5
F_SIZE = 6


@njit
def _predict(x, p, phi, q):
    """``x <- Phi x``, ``P <- Phi P Phi^T + Q`` for a block-diagonal ``Phi`` (six 2 x 2 blocks)."""
    n = x.shape[0]
    for b in range(BLOCKS):
        i = 2 * b
        f00 = phi[b, 0, 0]
        f01 = phi[b, 0, 1]
        f10 = phi[b, 1, 0]
        f11 = phi[b, 1, 1]
        x0 = x[i]
        x1 = x[i + 1]
        x[i] = f00 * x0 + f01 * x1
        x[i + 1] = f10 * x0 + f11 * x1
        for j in range(n):
            a0 = p[i, j]
            a1 = p[i + 1, j]
            p[i, j] = f00 * a0 + f01 * a1
            p[i + 1, j] = f10 * a0 + f11 * a1
    for b in range(BLOCKS):
        i = 2 * b
        f00 = phi[b, 0, 0]
        f01 = phi[b, 0, 1]
        f10 = phi[b, 1, 0]
        f11 = phi[b, 1, 1]
        for j in range(n):
            a0 = p[j, i]
            a1 = p[j, i + 1]
            p[j, i] = f00 * a0 + f01 * a1
            p[j, i + 1] = f10 * a0 + f11 * a1
    for i in range(n):
        for j in range(n):
            p[i, j] += q[i, j]


@njit
def _correct(x, p, h, r, y, work):
    """Scalar Kalman update with measurement ``y = h x + n``, ``var n = r``.

    Returns:
        ``(innovation, innovation variance)``.
    """
    n = x.shape[0]
    s = r
    nu = y
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += p[i, j] * h[j]
        work[i] = acc
        s += h[i] * acc
        nu -= h[i] * x[i]
    inv = 1.0 / s
    for i in range(n):
        k = work[i] * inv
        x[i] += k * nu
        for j in range(n):
            p[i, j] -= k * work[j]
    for i in range(n):
        if p[i, i] < 0.0:
            p[i, i] = 0.0
        for j in range(i):  # keep P symmetric against round-off
            v = 0.5 * (p[i, j] + p[j, i])
            p[i, j] = v
            p[j, i] = v
    return nu, s


@njit
def _dot(a, b):
    acc = 0.0
    for i in range(a.shape[0]):
        acc += a[i] * b[i]
    return acc


@njit
def _quat_multiply(a0, a1, a2, a3, b0, b1, b2, b3):
    return (
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    )


@njit
def _rotation(att, rot):
    """Rotation matrix of the quaternion in ``att`` (body -> nominal frame) into ``rot``."""
    w = att[A_Q]
    x = att[A_Q + 1]
    y = att[A_Q + 2]
    z = att[A_Q + 3]
    rot[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    rot[0, 1] = 2.0 * (x * y - w * z)
    rot[0, 2] = 2.0 * (x * z + w * y)
    rot[1, 0] = 2.0 * (x * y + w * z)
    rot[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    rot[1, 2] = 2.0 * (y * z - w * x)
    rot[2, 0] = 2.0 * (x * z - w * y)
    rot[2, 1] = 2.0 * (y * z + w * x)
    rot[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@njit
def _pull_levelling(att, pull):
    """Pull the levelling quaternion ``A_QG`` toward the attitude ``A_Q`` by ``pull``."""
    sign = 1.0
    if (
        att[A_Q] * att[A_QG]
        + att[A_Q + 1] * att[A_QG + 1]
        + att[A_Q + 2] * att[A_QG + 2]
        + (att[A_Q + 3] * att[A_QG + 3])
        < 0.0
    ):
        sign = -1.0
    norm = 0.0
    for i in range(4):
        v = att[A_QG + i] + pull * (sign * att[A_Q + i] - att[A_QG + i])
        att[A_QG + i] = v
        norm += v * v
    norm = math.sqrt(norm)
    for i in range(4):
        att[A_QG + i] /= norm


@njit
def _level_xy(att, f0, f1, f2):
    """The first two rows of the levelling quaternion's rotation applied to ``f``."""
    w = att[A_QG]
    x = att[A_QG + 1]
    y = att[A_QG + 2]
    z = att[A_QG + 3]
    r0 = (
        (1.0 - 2.0 * (y * y + z * z)) * f0 + 2.0 * (x * y - w * z) * f1 + 2.0 * (x * z + w * y) * f2
    )
    r1 = (
        2.0 * (x * y + w * z) * f0 + (1.0 - 2.0 * (x * x + z * z)) * f1 + 2.0 * (y * z - w * x) * f2
    )
    return r0, r1


@njit
def _set_quaternion(att, q0, q1, q2, q3):
    norm = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    att[A_Q] = q0 / norm
    att[A_Q + 1] = q1 / norm
    att[A_Q + 2] = q2 / norm
    att[A_Q + 3] = q3 / norm


@njit
def _line_step(line_x, line_p, par, y, valid, work4):
    r"""Extended Kalman filter of a line: heave ``u1`` rotating at ``omega``, bias ``b``.

    .. math:: u_{k+1} = R(\omega dt) u_k, \qquad y_k = -\omega^2 u_{1,k} + b_k + n_k

    Returns the normalised innovation squared ``nu^2 / S`` of the sample (``-1`` when it is
    not valid): about one on average when a line explains the measurement to its noise.
    """
    dt = par[P_DT]
    u1 = line_x[0]
    u2 = line_x[1]
    w = line_x[3]
    c = math.cos(w * dt)
    s = math.sin(w * dt)
    # P <- F P F^T + Q with F = [[c, -s, 0, j0], [s, c, 0, j1], [0, 0, 1, 0], [0, 0, 0, 1]]
    j0 = dt * (-s * u1 - c * u2)
    j1 = dt * (c * u1 - s * u2)
    line_x[0] = c * u1 - s * u2
    line_x[1] = s * u1 + c * u2
    for col in range(4):  # rows 0, 1 of F P
        a0 = line_p[0, col]
        a1 = line_p[1, col]
        a3 = line_p[3, col]
        line_p[0, col] = c * a0 - s * a1 + j0 * a3
        line_p[1, col] = s * a0 + c * a1 + j1 * a3
    for row in range(4):  # columns 0, 1 of (F P) F^T
        a0 = line_p[row, 0]
        a1 = line_p[row, 1]
        a3 = line_p[row, 3]
        line_p[row, 0] = c * a0 - s * a1 + j0 * a3
        line_p[row, 1] = s * a0 + c * a1 + j1 * a3
    line_p[0, 0] += par[P_LINE_QU]
    line_p[1, 1] += par[P_LINE_QU]
    line_p[2, 2] += par[P_LINE_QB]
    line_p[3, 3] += par[P_LINE_QW]
    if not valid:
        return -1.0
    w = line_x[3]
    h0 = -w * w
    h3 = -2.0 * w * line_x[0]
    nu = y - (h0 * line_x[0] + line_x[2])
    s_var = par[P_LINE_R]
    for i in range(4):
        ph = line_p[i, 0] * h0 + line_p[i, 2] + line_p[i, 3] * h3
        work4[i] = ph
    s_var += h0 * work4[0] + work4[2] + h3 * work4[3]
    for i in range(4):
        k = work4[i] / s_var
        line_x[i] += k * nu
        for j in range(4):
            line_p[i, j] -= k * work4[j]
    for i in range(4):
        if line_p[i, i] < 0.0:
            line_p[i, i] = 0.0
    if line_x[3] < 1e-3:
        line_x[3] = 1e-3
    return nu * nu / s_var if s_var > 0.0 else -1.0


@njit
def line_replay(line_x, line_p, par, record, work4):
    """:func:`_line_step` over the accelerations ``record`` (oldest first), all valid."""
    for k in range(record.shape[0]):
        _line_step(line_x, line_p, par, record[k], True, work4)


@njit
def _fir_step(ch, u, hist, ma, wts, fpar, fout, compute):
    """Two-rate FIR filters of channel ``ch``: push ``u``, write the outputs ``fout[ch, :F]``.

    The filters are :class:`._wiener.MixedFir` weights.
    ``hist`` (samples) and ``ma`` (their ``D``-sample moving means) are mirrored rings (each
    value stored at ``i`` and ``i + n``) so that the newest values are contiguous. ``fpar[ch]``:
    block ``D``, head ``H``, tail ``T``, ring position, number of filters, started. The rings
    are kept from the first sample on; the filters run when ``compute``.
    """
    d = int(fpar[ch, F_BLOCK])
    hh = int(fpar[ch, F_HEAD])
    nt = int(fpar[ch, F_TAIL])
    nh = hist.shape[1] // 2
    if fpar[ch, F_STARTED] == 0.0:  # first sample: the history starts at this value, not zero
        for i in range(2 * nh):
            hist[ch, i] = u
            ma[ch, i] = u
        fpar[ch, F_STARTED] = 1.0
    pos = (int(fpar[ch, F_POS]) + 1) % nh
    fpar[ch, F_POS] = pos
    hist[ch, pos] = u
    hist[ch, pos + nh] = u
    newest = pos + nh
    acc = 0.0
    for a in range(d):
        acc += hist[ch, newest - a]
    mean = acc / d
    ma[ch, pos] = mean
    ma[ch, pos + nh] = mean
    if not compute:
        return
    base = newest - hh
    for f in range(int(fpar[ch, F_COUNT])):
        w = wts[ch, f]
        acc = 0.0
        for i in range(hh):
            acc += w[i] * hist[ch, newest - i]
        for j in range(nt):
            acc += w[hh + j] * ma[ch, base - j * d]
        fout[ch, f] = acc


@njit
def step(
    gyro0,
    gyro1,
    gyro2,
    acc0,
    acc1,
    acc2,
    att,
    x,
    p,
    phi,
    q,
    h,
    r,
    rows,
    stats,
    bank,
    bank_state,
    bank_power,
    line_x,
    line_p,
    ring,
    beta,
    par,
    hist,
    ma,
    wts,
    fpar,
    fout,
    out,
    work,
    rotbuf,
):
    """Advance the estimator by one sample; the outputs are written to ``out``."""
    dt = par[P_DT]
    g = par[P_G]
    gyro_ok = math.isfinite(gyro0 + gyro1 + gyro2)
    acc_ok = math.isfinite(acc0 + acc1 + acc2)
    out[O_BRIDGED] = 0.0 if (gyro_ok and acc_ok) else 1.0
    att[A_COUNT] += 1.0
    rot = rotbuf
    if att[A_INIT] == 0.0:
        if not acc_ok:
            for i in range(OUT_SIZE):
                out[i] = 0.0
            out[O_BRIDGED] = 1.0
            return
        roll0 = math.atan2(acc1, acc2)
        pitch0 = math.atan2(-acc0, math.hypot(acc1, acc2))
        cr = math.cos(0.5 * roll0)
        sr = math.sin(0.5 * roll0)
        cp = math.cos(0.5 * pitch0)
        sp = math.sin(0.5 * pitch0)
        _set_quaternion(att, cp * cr, cp * sr, sp * cr, -sp * sr)
        for i in range(4):
            att[A_QG + i] = att[A_Q + i]
        att[A_INIT] = 1.0
    # ---------------------------------------------------------------- attitude propagation
    # The gyros sample the rate at the sample times: the step from the last sample to this
    # one turns by the mean of the two rates (trapezoidal rule). The rate of this sample alone
    # would lead the attitude by half a period (0.015-0.038 deg, moderate sea), and its
    # product with the vertical specific force moves the levelled horizontal acceleration at
    # the wave groups' difference frequencies, below the sea's band.
    if gyro_ok:
        w0 = gyro0 - att[A_BG]
        w1 = gyro1 - att[A_BG + 1]
        w2 = gyro2 - att[A_BG + 2]
        if att[A_GYRO_OK] != 0.0:
            m0 = 0.5 * (att[A_W] + w0)
            m1 = 0.5 * (att[A_W + 1] + w1)
            m2 = 0.5 * (att[A_W + 2] + w2)
        else:
            m0, m1, m2 = w0, w1, w2
        att[A_W] = w0
        att[A_W + 1] = w1
        att[A_W + 2] = w2
        att[A_GYRO_OK] = 1.0
    else:  # hold the last rate through a gyro dropout
        w0 = att[A_W]
        w1 = att[A_W + 1]
        w2 = att[A_W + 2]
        m0, m1, m2 = w0, w1, w2
    angle = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2) * dt
    if angle > 0.0:
        half = 0.5 * angle
        k = math.sin(half) / (angle / dt)
        q0, q1, q2, q3 = _quat_multiply(
            att[A_Q],
            att[A_Q + 1],
            att[A_Q + 2],
            att[A_Q + 3],
            math.cos(half),
            k * m0,
            k * m1,
            k * m2,
        )
        _set_quaternion(att, q0, q1, q2, q3)
        g0, g1, g2, g3 = _quat_multiply(
            att[A_QG],
            att[A_QG + 1],
            att[A_QG + 2],
            att[A_QG + 3],
            math.cos(half),
            k * m0,
            k * m1,
            k * m2,
        )
        att[A_QG] = g0
        att[A_QG + 1] = g1
        att[A_QG + 2] = g2
        att[A_QG + 3] = g3
    _pull_levelling(att, par[P_LEVEL_PULL])
    _rotation(att, rot)
    roll = math.atan2(rot[2, 1], rot[2, 2])
    pitch = -math.asin(max(-1.0, min(1.0, rot[2, 0])))
    sr = math.sin(roll)
    cr = math.cos(roll)
    yaw_rate = (w1 * sr + w2 * cr) / math.cos(pitch)
    # ---------------------------------------------------------------- wave channels
    for c in range(CHANNELS):
        _predict(x[c], p[c], phi[c], q[c])
    if gyro_ok:
        _correct(x[YAW], p[YAW], h[YAW], r[YAW], yaw_rate, work)
    psi_w = _dot(rows[YAW, 0], x[YAW])
    psi_nom = math.atan2(rot[1, 0], rot[0, 0])
    psi_m = psi_nom - psi_w
    att[A_PSIM] = psi_m
    cm = math.cos(psi_m)
    sm = math.sin(psi_m)
    ring_pos = int(att[A_RING])
    size = ring.shape[1]
    ring[0, ring_pos] = _dot(rows[HEAVE, 0], x[HEAVE])  # prior heave
    ring[1, ring_pos] = 0.0
    if acc_ok:
        an0 = rot[0, 0] * acc0 + rot[0, 1] * acc1 + rot[0, 2] * acc2
        an1 = rot[1, 0] * acc0 + rot[1, 1] * acc1 + rot[1, 2] * acc2
        an2 = rot[2, 0] * acc0 + rot[2, 1] * acc1 + rot[2, 2] * acc2 - g
        am0 = cm * an0 + sm * an1
        am1 = -sm * an0 + cm * an1
        nu, s = _correct(x[HEAVE], p[HEAVE], h[HEAVE], r[HEAVE], an2, work)
        ring[1, ring_pos] = nu / s
        _correct(x[SURGE], p[SURGE], h[SURGE], r[SURGE], am0, work)
        _correct(x[SWAY], p[SWAY], h[SWAY], r[SWAY], am1, work)
        uz = an2
        # the horizontal Wiener filters' input, levelled with the gyro-propagated quaternion:
        # its tilt error is the gyros' slow drift (which the filters reject), not the tilt
        # channels' wave-frequency corrections
        b0, b1 = _level_xy(att, acc0, acc1, acc2)
        ux = cm * b0 + sm * b1
        uy = -sm * b0 + cm * b1
        # resonator bank on the vertical acceleration
        xa = an2
        x1 = att[A_BX]
        x2 = att[A_BX + 1]
        alpha = par[P_BANK_ALPHA]
        for i in range(bank.shape[0]):
            yv = (
                bank[i, 0] * (xa - x2)
                - bank[i, 1] * bank_state[i, 0]
                - bank[i, 2] * bank_state[i, 1]
            )
            bank_state[i, 1] = bank_state[i, 0]
            bank_state[i, 0] = yv
            bank_power[i] += alpha * (yv * yv - bank_power[i])
        att[A_BX + 1] = x1
        att[A_BX] = xa
    else:
        an2 = 0.0
        # bridge the dropout with the models' expected accelerations
        uz = _dot(h[HEAVE, :WAVE], x[HEAVE, :WAVE]) + x[HEAVE, EXTRA]
        ux = _dot(h[SURGE, :WAVE], x[SURGE, :WAVE])
        uy = _dot(h[SWAY, :WAVE], x[SWAY, :WAVE])
    fir_on = par[P_FIR_ON] != 0.0
    _fir_step(0, uz, hist, ma, wts, fpar, fout, fir_on)
    _fir_step(1, ux, hist, ma, wts, fpar, fout, fir_on)
    _fir_step(2, uy, hist, ma, wts, fpar, fout, fir_on)
    if par[P_LINE_ON] != 0.0:
        nis = _line_step(line_x, line_p, par, an2, acc_ok, work)
        if nis >= 0.0:  # the line's mean normalised innovation (memory: P_NIS_ALPHA)
            stats[CHANNELS, 3] += 1.0
            weight = max(par[P_NIS_ALPHA], 1.0 / stats[CHANNELS, 3])
            stats[CHANNELS, 2] += weight * (nis - stats[CHANNELS, 2])
    # ---------------------------------------------------------------- error-state feedback
    dtx = x[SWAY, EXTRA]
    dbx = x[SWAY, EXTRA + 1]
    dty = x[SURGE, EXTRA]
    dby = x[SURGE, EXTRA + 1]
    dbz = x[YAW, EXTRA]
    x[SWAY, EXTRA] = 0.0
    x[SWAY, EXTRA + 1] = 0.0
    x[SURGE, EXTRA] = 0.0
    x[SURGE, EXTRA + 1] = 0.0
    x[YAW, EXTRA] = 0.0
    att[A_BG] += dbx
    att[A_BG + 1] += dby
    att[A_BG + 2] += dbz
    dnx = cm * dtx - sm * dty
    dny = sm * dtx + cm * dty
    q0, q1, q2, q3 = _quat_multiply(
        1.0, 0.5 * dnx, 0.5 * dny, 0.0, att[A_Q], att[A_Q + 1], att[A_Q + 2], att[A_Q + 3]
    )
    _set_quaternion(att, q0, q1, q2, q3)
    _rotation(att, rot)
    roll = math.atan2(rot[2, 1], rot[2, 2])
    pitch = -math.asin(max(-1.0, min(1.0, rot[2, 0])))
    _correct(x[PITCH], p[PITCH], h[PITCH], r[PITCH], pitch, work)
    # ---------------------------------------------------------------- outputs
    heave_bb = _dot(rows[HEAVE, 0], x[HEAVE])
    heave_rate = _dot(rows[HEAVE, 1], x[HEAVE])
    if fir_on:
        heave_bb = fout[0, 0]
        heave_rate = fout[0, 1]
    heave_line = line_x[0]
    line_mode = par[P_LINE_MODE] != 0.0 and par[P_LINE_ON] != 0.0
    heave = heave_bb
    if line_mode:
        heave = heave_line
        heave_rate = -line_x[3] * line_x[1]
    surge = _dot(rows[SURGE, 0], x[SURGE])
    sway = _dot(rows[SWAY, 0], x[SWAY])
    surge_rate = _dot(rows[SURGE, 1], x[SURGE])
    sway_rate = _dot(rows[SWAY, 1], x[SWAY])
    if fir_on:
        surge = fout[1, 0]
        surge_rate = fout[1, 1]
        sway = fout[2, 0]
        sway_rate = fout[2, 1]
    if line_mode and par[P_HLINE_ON] != 0.0:
        # a regular wave moves every axis at its frequency: surge and sway are the heave
        # line's phasor z = u1 + i u2 times (alpha + i beta), fitted to their record
        u1 = line_x[0]
        u2 = line_x[1]
        wl = line_x[3]
        ax, bx, ay, by = par[P_HLINE], par[P_HLINE + 1], par[P_HLINE + 2], par[P_HLINE + 3]
        surge = ax * u1 - bx * u2
        surge_rate = -wl * (ax * u2 + bx * u1)
        sway = ay * u1 - by * u2
        sway_rate = -wl * (ay * u2 + by * u1)
    # lever arm: sensor displacement = point displacement + (R_M - I) r, R_M body -> M
    lx = par[P_LEVER]
    ly = par[P_LEVER + 1]
    lz = par[P_LEVER + 2]
    lever_z = 0.0
    if lx != 0.0 or ly != 0.0 or lz != 0.0:
        # R_M = Rz(-psi_m) R
        m00 = cm * rot[0, 0] + sm * rot[1, 0]
        m01 = cm * rot[0, 1] + sm * rot[1, 1]
        m02 = cm * rot[0, 2] + sm * rot[1, 2]
        m10 = -sm * rot[0, 0] + cm * rot[1, 0]
        m11 = -sm * rot[0, 1] + cm * rot[1, 1]
        m12 = -sm * rot[0, 2] + cm * rot[1, 2]
        rx = m00 * lx + m01 * ly + m02 * lz - lx
        ry = m10 * lx + m11 * ly + m12 * lz - ly
        lever_z = rot[2, 0] * lx + rot[2, 1] * ly + rot[2, 2] * lz - lz
        # omega x r in the body frame, to the M frame
        c0 = w1 * lz - w2 * ly
        c1 = w2 * lx - w0 * lz
        c2 = w0 * ly - w1 * lx
        surge -= rx
        sway -= ry
        heave -= lever_z
        surge_rate -= m00 * c0 + m01 * c1 + m02 * c2
        sway_rate -= m10 * c0 + m11 * c1 + m12 * c2
        heave_rate -= rot[2, 0] * c0 + rot[2, 1] * c1 + rot[2, 2] * c2
    ring[2, ring_pos] = lever_z
    out[O_LEVER_Z] = lever_z
    # heading-following frame: rotate the level-frame horizontal motion by the wave yaw
    cw = math.cos(psi_w)
    sw = math.sin(psi_w)
    out[O_SURGE] = cw * surge + sw * sway
    out[O_SWAY] = -sw * surge + cw * sway
    out[O_SURGE_RATE] = cw * surge_rate + sw * sway_rate
    out[O_SWAY_RATE] = -sw * surge_rate + cw * sway_rate
    out[O_ROLL] = roll
    out[O_PITCH] = pitch
    out[O_YAW] = psi_w
    out[O_YAW_RATE] = yaw_rate - x[YAW, EXTRA]
    out[O_HEAVE] = heave
    out[O_HEAVE_RATE] = heave_rate
    out[O_LINE] = 1.0 if line_mode else 0.0
    out[O_BIAS_GX] = att[A_BG]
    out[O_BIAS_GY] = att[A_BG + 1]
    out[O_BIAS_GZ] = att[A_BG + 2]
    out[O_BIAS_AZ] = x[HEAVE, EXTRA]
    out[O_HEAVE_BB] = heave_bb
    out[O_HEAVE_LINE] = heave_line
    # ---------------------------------------------------------------- delayed heave
    lag = int(par[P_LAG])
    old = (ring_pos - lag) % size
    if line_mode:
        wl = line_x[3] * lag * dt
        delayed = math.cos(wl) * line_x[0] + math.sin(wl) * line_x[1]
    elif fir_on:
        delayed = fout[0, 2]
    else:
        delayed = ring[0, old]
        for m in range(lag + 1):
            delayed += beta[m] * ring[1, (old + m) % size]
    out[O_DELAYED] = delayed - ring[2, old]
    att[A_RING] = float((ring_pos + 1) % size)
    # never a non-finite output: a diverged channel is zeroed and the sample flagged
    for c in range(CHANNELS):
        if not math.isfinite(_dot(x[c], x[c])):
            for i in range(STATES):
                x[c, i] = 0.0
            out[O_BRIDGED] = 1.0
    for i in range(OUT_SIZE):
        if not math.isfinite(out[i]):
            out[i] = 0.0
            out[O_BRIDGED] = 1.0
    # ---------------------------------------------------------------- adaptation statistics
    att[A_SINCE] += 1.0
    if att[A_SINCE] >= par[P_STRIDE]:
        att[A_SINCE] = 0.0
        att[A_NSTAT] += 1.0
        a = max(par[P_ALPHA], 1.0 / att[A_NSTAT])
        for c in range(CHANNELS):
            z = _dot(rows[c, 0], x[c])
            v = _dot(rows[c, 1], x[c])
            stats[c, 0] += a * (z * z - stats[c, 0])
            stats[c, 1] += a * (v * v - stats[c, 1])
        if fir_on:  # the adaptation statistics of the FIR outputs (rows 0..2 of stats col 2, 3)
            for c in range(3):
                stats[c, 2] += a * (fout[c, 0] * fout[c, 0] - stats[c, 2])
                stats[c, 3] += a * (fout[c, 1] * fout[c, 1] - stats[c, 3])
        d = heave_line - heave_bb
        att[A_NLINE] += 1.0
        al = max(par[P_ALPHA], 1.0 / att[A_NLINE])
        stats[CHANNELS, 0] += al * (d * d - stats[CHANNELS, 0])
        stats[CHANNELS, 1] += al * (heave_line * heave_line - stats[CHANNELS, 1])


@njit
def advance(
    gyro,
    accel,
    att,
    x,
    p,
    phi,
    q,
    h,
    r,
    rows,
    stats,
    bank,
    bank_state,
    bank_power,
    line_x,
    line_p,
    ring,
    beta,
    par,
    hist,
    ma,
    wts,
    fpar,
    fout,
    outs,
    work,
    rotbuf,
):
    """Run :func:`step` over the rows of ``gyro`` and ``accel``; outputs into rows of ``outs``."""
    for k in range(gyro.shape[0]):
        step(
            gyro[k, 0],
            gyro[k, 1],
            gyro[k, 2],
            accel[k, 0],
            accel[k, 1],
            accel[k, 2],
            att,
            x,
            p,
            phi,
            q,
            h,
            r,
            rows,
            stats,
            bank,
            bank_state,
            bank_power,
            line_x,
            line_p,
            ring,
            beta,
            par,
            hist,
            ma,
            wts,
            fpar,
            fout,
            outs[k],
            work,
            rotbuf,
        )
