"""The task-exact thesis-arm step as a small C kernel, compiled at first use, with a fallback.

The kernel evaluates, for the thesis arm and its standard limits (one position box, speed
limits, one set of valves, one pump budget), exactly what :meth:`Resolver._step_lex3` does in
Python, in the same order of operations: the Jacobian (eq. 3.29), the cylinder levers
(eq. 3.4), the merged per-joint bounds, the pump rows, the null-space line of
:func:`redundancy.resolvers.lexicographic.line_step3` and its clipped scalar. It answers only the
common cases, the task met with no limit active (status ``MET``) or with a limit active
(``LIMITED``: the caller names the active limits from the merged bounds it returns), and reports
every other case (the task infeasible, a singular Jacobian) to the caller, which then takes the
Python path. So results are the Python path's, to round-off, whether or not a compiler exists.

The library is built with the system C compiler (``$CC``, ``cc``, ``gcc`` or ``clang``;
``-O2 -ffp-contract=off``) into ``~/.cache/redundancy/resolvers`` (``$XDG_CACHE_HOME``
honoured), keyed by the hash of its source, and called through :mod:`ctypes`. Setting
``REDUNDANCY_NO_KERNEL=1`` keeps everything on the Python path. A compiled step reports its whole
time as ``solve_time`` (``build_time`` 0): forming and solving are one call.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from ..limits import CylinderStrokeLimit, JointPositionLimit, JointVelocityLimit, ValveFlowLimit

__all__ = ["LineKernel", "load_kernel"]

SOURCE = r"""
#include <math.h>

/* p: parameters (see load_kernel), q: configuration, u: task velocity; out: x[3], residual,
   the number of active-limit records and the records (limit, index, margin). Returns 0 when the
   task is met with no limit active, 2 when it is met with a limit at (or within the tolerance
   of) its bound, 1 otherwise (the caller takes the Python path). */
int line_step(const double *p, double q0, double q1, double q2, double u0, double u1,
              double dt, double *out)
{
    const double l1 = p[0], l23 = p[1], gain = p[2], tol = p[3], sing = p[4];
    const double *blo = p + 5, *bhi = p + 8, *rec = p + 11, *slo = p + 14, *shi = p + 17;
    const double *flows = p + 20, *d = p + 23;
    const double *cyl = p + 26;   /* per joint: kind (1 lever, 0 unit), a, b, alpha, sign */
    const double *up = p + 41, *down = p + 44;   /* pump coefficients per unit piston speed */
    const double has_valve = p[47], has_pump = p[48];
    double q[3] = {q0, q1, q2}, lv[3], lo[3], hi[3];
    double s = gain / dt;
    int i;
    for (i = 0; i < 3; i++) {
        const double *c = cyl + 5 * i;
        if (c[0] > 0.5) {
            double gamma = c[4] * q[i] + c[3];
            double len = sqrt(c[1] * c[1] + c[2] * c[2] - 2.0 * c[1] * c[2] * cos(gamma));
            lv[i] = c[4] * c[1] * c[2] * sin(gamma) / len;
        } else {
            lv[i] = 1.0;
        }
    }
    for (i = 0; i < 3; i++) {
        double r = rec[i], qi = q[i];
        double upb = (bhi[i] - qi) * s, downb = (blo[i] - qi) * s;
        double top = shi[i], bottom = slo[i];
        if (upb < -r) upb = -r;
        if (downb > r) downb = r;
        if (has_valve > 0.5) {
            double m = lv[i];
            if (m != 0.0) {
                double v = flows[i] / (m > 0.0 ? m : -m);
                if (v < top) top = v;
                if (-v > bottom) bottom = -v;
            }
        }
        hi[i] = upb < top ? upb : top;
        lo[i] = downb > bottom ? downb : bottom;
        if (lo[i] > hi[i]) return 1;
    }
    double c12 = cos(q0 + q1), s12 = sin(q0 + q1), rr = l23 + q2;
    double a1 = -rr * s12, a2 = c12, b1 = rr * c12, b2 = s12;
    double a0 = a1 - l1 * sin(q0), b0 = b1 + l1 * cos(q0);
    double n0 = a1 * b2 - a2 * b1, n1 = a2 * b0 - a0 * b2, n2 = a0 * b1 - a1 * b0;
    double nn = n0 * n0 + n1 * n1 + n2 * n2;
    if (!(nn > sing * (a0 * a0 + a1 * a1 + a2 * a2) * (b0 * b0 + b1 * b1 + b2 * b2))) return 1;
    double dw[3] = {d[0], d[1], d[2]};
    if (p[94] > 0.5) {   /* qp-condition weights, as Resolver._condition_weights */
        const int red = (int)p[95];
        const double infl = p[96], rw = p[97], *qlo = p + 98, *qhi = p + 101;
        double worst = 0.0;
        for (i = 0; i < 3; i++) {
            if (i == red) continue;
            double span = qhi[i] - qlo[i];
            double d1 = q[i] - qlo[i], d2 = qhi[i] - q[i];
            double dist = d1 <= d2 ? d1 : d2;
            double pr = 1.0;
            if (span > 0) {
                double v = 1.0 - dist / (infl * span);
                pr = v > 0.0 ? v : 0.0;
            }
            if (pr > 1.0) pr = 1.0;
            dw[i] *= 1.0 + rw * pr * pr;
            if (pr > worst) worst = pr;
        }
        dw[red] *= 1.0 + rw * ((1.0 - worst) * (1.0 - worst));
    }
    double w0 = 1.0 / dw[0], w1 = 1.0 / dw[1], w2 = 1.0 / dw[2];
    double wa0 = w0 * a0, wa1 = w1 * a1, wa2 = w2 * a2;
    double wb0 = w0 * b0, wb1 = w1 * b1, wb2 = w2 * b2;
    double m00 = a0 * wa0 + a1 * wa1 + a2 * wa2;
    double m01 = a0 * wb0 + a1 * wb1 + a2 * wb2;
    double m11 = b0 * wb0 + b1 * wb1 + b2 * wb2;
    double k = 1.0 / (m00 * m11 - m01 * m01);
    double i00 = m11 * k, i01 = -m01 * k, i11 = m00 * k;
    double xp[3], nv[3] = {n0, n1, n2};
    xp[0] = (wa0 * i00 + wb0 * i01) * u0 + (wa0 * i01 + wb0 * i11) * u1;
    xp[1] = (wa1 * i00 + wb1 * i01) * u0 + (wa1 * i01 + wb1 * i11) * u1;
    xp[2] = (wa2 * i00 + wb2 * i01) * u0 + (wa2 * i01 + wb2 * i11) * u1;
    double lo_s = -INFINITY, hi_s = INFINITY, t;
    for (i = 0; i < 3; i++) {
        double c = nv[i], pp = xp[i];
        if (c > 0.0) {
            t = (hi[i] - pp) / c; if (t < hi_s) hi_s = t;
            t = (lo[i] - pp) / c; if (t > lo_s) lo_s = t;
        } else if (c < 0.0) {
            t = (lo[i] - pp) / c; if (t < hi_s) hi_s = t;
            t = (hi[i] - pp) / c; if (t > lo_s) lo_s = t;
        } else if (pp > hi[i] || pp < lo[i]) {
            return 1;
        }
    }
    if (has_pump > 0.5) {
        int pat;
        for (pat = 0; pat < 8; pat++) {   /* sign patterns in itertools.product((1, -1)) order */
            double g0 = ((pat & 4) ? down[0] : up[0]) * lv[0];
            double g1 = ((pat & 2) ? down[1] : up[1]) * lv[1];
            double g2 = ((pat & 1) ? down[2] : up[2]) * lv[2];
            double c = g0 * n0 + g1 * n1 + g2 * n2;
            double r = 1.0 - (g0 * xp[0] + g1 * xp[1] + g2 * xp[2]);
            if (c > 0.0) { t = r / c; if (t < hi_s) hi_s = t; }
            else if (c < 0.0) { t = r / c; if (t > lo_s) lo_s = t; }
            else if (r < 0.0) return 1;
        }
    }
    if (!(lo_s <= hi_s)) return 1;
    double sv = 0.0 > hi_s ? hi_s : (0.0 < lo_s ? lo_s : 0.0);
    double x[3];
    int active = 0;
    for (i = 0; i < 3; i++) {
        double v = xp[i] + sv * nv[i];
        x[i] = v > hi[i] ? hi[i] : (v < lo[i] ? lo[i] : v);
        if (hi[i] - x[i] <= tol * (1.0 + fabs(hi[i])) || x[i] - lo[i] <= tol * (1.0 + fabs(lo[i])))
            active = 1;
    }
    if (has_pump > 0.5) {
        double total = 0.0;
        for (i = 0; i < 3; i++) {
            double v = lv[i] * x[i];
            total += v >= 0.0 ? up[i] * v : down[i] * v;
        }
        if (total >= 1.0 - tol) active = 1;
    }
    double e0 = a0 * x[0] + a1 * x[1] + a2 * x[2] - u0;
    double e1 = b0 * x[0] + b1 * x[1] + b2 * x[2] - u1;
    out[0] = x[0]; out[1] = x[1]; out[2] = x[2];
    out[3] = sqrt(e0 * e0 + e1 * e1);
    out[4] = 0.0;
    if (!active) return 0;
    /* Name the active limits as Resolver._report does: each box limit (descriptors at p + 49,
       in the resolver's order) at the joint sides where the merged bound is active, then the
       pump rows when the pump is at its budget. Records (limit, index, margin) from out[5]. */
    int near_hi[3], near_lo[3], count = 0, kk, j;
    for (i = 0; i < 3; i++) {
        near_hi[i] = hi[i] - x[i] <= tol * (1.0 + fabs(hi[i]));
        near_lo[i] = x[i] - lo[i] <= tol * (1.0 + fabs(lo[i]));
    }
    const double nbox = p[48 + 1 + 44];
    for (kk = 0; kk < (int)nbox; kk++) {
        const double *bx = p + 49 + 11 * kk;
        double la[3], lb[3];
        for (j = 0; j < 3; j++) {
            if (bx[0] == 1.0) {          /* position box: position_bounds */
                double sc = bx[7] / dt, r = bx[8 + j];
                double upb = (bx[4 + j] - q[j]) * sc, downb = (bx[1 + j] - q[j]) * sc;
                if (upb < -r) upb = -r;
                if (downb > r) downb = r;
                la[j] = downb; lb[j] = upb;
            } else if (bx[0] == 2.0) {   /* speed limit */
                la[j] = -bx[1 + j]; lb[j] = bx[1 + j];
            } else {                     /* valve: flow / |area dc/dq| */
                double lev = fabs(bx[1 + j] * lv[j]);
                lb[j] = lev > 0.0 ? bx[4] / lev : INFINITY;
                la[j] = -lb[j];
            }
        }
        for (j = 0; j < 3; j++) {
            if (near_hi[j]) {
                double m = lb[j] - x[j];
                if (m <= tol * (1.0 + fabs(lb[j])) && count < 24) {
                    out[5 + 3 * count] = kk; out[6 + 3 * count] = j; out[7 + 3 * count] = m;
                    count++;
                }
            }
            if (near_lo[j]) {
                double m = x[j] - la[j];
                if (m <= tol * (1.0 + fabs(la[j])) && count < 24) {
                    out[5 + 3 * count] = kk; out[6 + 3 * count] = j; out[7 + 3 * count] = m;
                    count++;
                }
            }
        }
    }
    if (has_pump > 0.5) {
        double total = 0.0;
        for (i = 0; i < 3; i++) {
            double v = lv[i] * x[i];
            total += v >= 0.0 ? up[i] * v : down[i] * v;
        }
        if (total >= 1.0 - tol) {
            int pat;
            for (pat = 0; pat < 8; pat++) {
                double g0 = ((pat & 4) ? down[0] : up[0]) * lv[0];
                double g1 = ((pat & 2) ? down[1] : up[1]) * lv[1];
                double g2 = ((pat & 1) ? down[2] : up[2]) * lv[2];
                double m = 1.0 - (0.0 + g0 * x[0] + g1 * x[1] + g2 * x[2]);
                if (m <= tol * 2.0 && count < 24) {
                    out[5 + 3 * count] = nbox; out[6 + 3 * count] = pat; out[7 + 3 * count] = m;
                    count++;
                }
            }
        }
    }
    out[4] = count;
    return 2;
}

/* line_step over B problems: Q (B, 3), U (B, 2) row-major; X (B, 3); code per problem:
   0 met (no limit named), 2 met with a limit active, 1 for the Python path (X row zero). */
void line_batch(const double *p, long B, const double *Q, const double *U, double dt,
                double *X, int *code)
{
    double out[5 + 3 * 24];
    long b;
    for (b = 0; b < B; b++) {
        const double *q = Q + 3 * b, *u = U + 2 * b;
        int c = line_step(p, q[0], q[1], q[2], u[0], u[1], dt, out);
        if (c == 1) {
            X[3 * b] = X[3 * b + 1] = X[3 * b + 2] = 0.0;
        } else {
            X[3 * b] = out[0]; X[3 * b + 1] = out[1]; X[3 * b + 2] = out[2];
            if (c == 2 && out[4] == 0.0) c = 0;
        }
        code[b] = c;
    }
}
"""

N_PARAMS = 49 + 4 * 11 + 1 + 10


def _cache_dir() -> Path:
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    path = Path(root) / "redundancy" / "resolvers"
    try:
        path.mkdir(parents=True, exist_ok=True)
        return path
    except OSError:
        return Path(tempfile.mkdtemp(prefix="redundancy-resolvers-"))


def _compiler() -> str | None:
    for name in (os.environ.get("CC", ""), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return name
    return None


_LIBRARY: ctypes.CDLL | None = None
_TRIED = False


def _library() -> ctypes.CDLL | None:
    """The compiled kernel library, built once per source version; ``None`` without a compiler."""
    global _LIBRARY, _TRIED
    if _TRIED:
        return _LIBRARY
    _TRIED = True
    if os.environ.get("REDUNDANCY_NO_KERNEL"):
        return None
    compiler = _compiler()
    if compiler is None:
        return None
    digest = hashlib.sha256(SOURCE.encode()).hexdigest()[:16]
    folder = _cache_dir()
    library = folder / f"line_step_{digest}.so"
    try:
        if not library.exists():
            c_file = folder / f"line_step_{digest}.c"
            c_file.write_text(SOURCE)
            tmp = folder / f"line_step_{digest}.{os.getpid()}.tmp"
            subprocess.run(
                [
                    compiler,
                    "-O2",
                    "-ffp-contract=off",
                    "-shared",
                    "-fPIC",
                    "-o",
                    str(tmp),
                    str(c_file),
                    "-lm",
                ],
                check=True,
                capture_output=True,
            )
            os.replace(tmp, library)
        lib = ctypes.CDLL(str(library))
    except (OSError, subprocess.CalledProcessError):
        return None
    fn = lib.line_step
    cd = ctypes.c_double
    fn.argtypes = [ctypes.c_void_p, cd, cd, cd, cd, cd, cd, ctypes.c_void_p]
    fn.restype = ctypes.c_int
    batch = lib.line_batch
    batch.argtypes = [
        ctypes.c_void_p,
        ctypes.c_long,
        ctypes.c_void_p,
        ctypes.c_void_p,
        cd,
        ctypes.c_void_p,
        ctypes.c_void_p,
    ]
    batch.restype = None
    _LIBRARY = lib
    return lib


class LineKernel:
    """The compiled step bound to one resolver's arm, limits and weights.

    Args:
        params: The 49 parameters of :func:`pack`.

    Attributes:
        out: The output buffer of the last call: ``x`` (3), the residual, the number ``k`` of
            active-limit records and ``k`` records ``(limit, index, margin)``; ``limit`` indexes
            :attr:`names`.
        names: Limit names: the box limits in the resolver's order, then the pump.
    """

    def __init__(self, fn, batch, params: list[float], names: list[str]) -> None:
        self.names = names
        self._params = (ctypes.c_double * N_PARAMS)(*params)
        self.out = (ctypes.c_double * (5 + 3 * 24))()
        self._fn = fn
        self._batch = batch
        self._p = ctypes.addressof(self._params)
        self._o = ctypes.addressof(self.out)

    def batch(self, Q: np.ndarray, U: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """The kernel over a batch: ``X (B, 3)`` and codes ``(B,)``.

        Codes: 0 met, 2 met with a limit active, 1 for the Python path (``X`` row zero).
        """
        Q = np.ascontiguousarray(Q, dtype=np.float64)
        U = np.ascontiguousarray(U, dtype=np.float64)
        B = Q.shape[0]
        X = np.empty((B, 3))
        code = np.empty(B, dtype=np.int32)
        self._batch(
            self._p, B, Q.ctypes.data, U.ctypes.data, float(dt), X.ctypes.data, code.ctypes.data
        )
        return X, code

    def __call__(self, q: list[float], u: list[float], dt: float) -> int:
        """Run the kernel; returns its code.

        Codes: 0 met with no limit active, 2 met with a limit active (see ``out``), 1 for the
        Python path (crossed bounds, an infeasible task, a singular Jacobian).
        """
        return self._fn(self._p, q[0], q[1], q[2], u[0], u[1], dt, self._o)


def load_kernel(resolver: object) -> LineKernel | None:
    """A :class:`LineKernel` for ``resolver`` if its set-up is the kernel's, else ``None``.

    The kernel covers ``qp-pinv`` and ``qp-condition`` on a revolute-revolute-prismatic arm
    with the standard
    limit set (one position box, speed limits, at most one valve set and one pump budget,
    nothing else) and no secondary objective.
    """
    r = resolver
    fused = r._fused  # type: ignore[attr-defined]
    if (
        r.method not in ("qp-pinv", "qp-condition")  # type: ignore[attr-defined]
        or not r._inline_rrp  # type: ignore[attr-defined]
        or r._has_secondary  # type: ignore[attr-defined]
        or not fused._simple3
        or len(fused.pumps) > 1
        or fused.other_rows
    ):
        return None
    blo, bhi, gain, rec, slo, shi, valve, flows = fused._plain
    pump = fused.pumps[0] if fused.pumps else None
    levers_source = valve.cylinders if valve is not None else (pump.cylinders if pump else None)
    if valve is not None and pump is not None and pump.cylinders is not valve.cylinders:
        return None
    cyl: list[float] = []
    if levers_source is not None:
        for c in levers_source.cylinders:
            if hasattr(c, "alpha"):
                cyl += [1.0, float(c.a), float(c.b), float(c.alpha), float(c.sign)]
            else:
                cyl += [0.0, 0.0, 0.0, 0.0, 0.0]
    else:
        cyl = [0.0] * 15
    if pump is not None and list(map(list, pump._coef)) != [
        [pump._up[i] if not (k >> (2 - i)) & 1 else pump._down[i] for i in range(3)]
        for k in range(8)
    ]:
        return None
    lib = _library()
    if lib is None:
        return None
    l1, l2, l3 = r.arm._length  # type: ignore[attr-defined]
    from .lexicographic import SINGULAR

    params = [
        float(l1),
        float(l2 + l3),
        float(gain),
        float(r.active_tolerance),  # type: ignore[attr-defined]
        SINGULAR,
        *map(float, blo),
        *map(float, bhi),
        *map(float, rec),
        *map(float, slo),
        *map(float, shi),
        *map(float, flows),
        *map(float, r._dl),  # type: ignore[attr-defined]
        *cyl,
        *(pump._up if pump else [0.0] * 3),
        *(pump._down if pump else [0.0] * 3),
        1.0 if valve is not None else 0.0,
        1.0 if pump is not None else 0.0,
    ]
    boxes: list[float] = []
    for lim in fused.box:
        if isinstance(lim, (JointPositionLimit, CylinderStrokeLimit)):
            boxes += [1.0, *lim.lower, *lim.upper, float(lim.gain), *lim.recovery]
        elif isinstance(lim, JointVelocityLimit):
            boxes += [2.0, *lim.limit, *[0.0] * 7]
        elif isinstance(lim, ValveFlowLimit) and lim is valve:
            boxes += [3.0, *lim._area, float(lim.flow), *[0.0] * 6]
        else:
            return None
    if len(fused.box) > 4:
        return None
    boxes += [0.0] * (44 - len(boxes))
    params += [float(v) for v in boxes] + [float(len(fused.box))]
    if r._condition:  # type: ignore[attr-defined]
        qlo, qhi = r._qbox  # type: ignore[attr-defined]
        params += [
            1.0,
            float(r.redundant_joint),  # type: ignore[attr-defined]
            float(r.influence),  # type: ignore[attr-defined]
            float(r.redundant_weight),  # type: ignore[attr-defined]
            *map(float, qlo),
            *map(float, qhi),
        ]
    else:
        params += [0.0] * 10
    if len(params) != N_PARAMS:
        return None
    names = [lim.name for lim in fused.box] + ([pump.name] if pump is not None else [])
    return LineKernel(lib.line_step, lib.line_batch, params, names)
