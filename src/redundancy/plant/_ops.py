"""Elementwise operations that work on both numpy arrays and CasADi ``SX`` expressions.

The plant's physics is written once against this small namespace, so the same functions build
the compiled CasADi step and can be evaluated directly on numpy arrays (tests, scripts).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["clip", "fabs", "floor", "fmax", "fmin", "is_symbolic", "sign", "sqrt", "tanh", "where"]


def is_symbolic(*values: object) -> bool:
    """Whether any value is a CasADi symbolic expression."""
    return any(isinstance(v, (ca.SX, ca.MX)) for v in values)


def where(condition, if_true, if_false):
    """``condition ? if_true : if_false`` elementwise."""
    if is_symbolic(condition, if_true, if_false):
        return ca.if_else(condition, if_true, if_false)
    return np.where(condition, if_true, if_false)


def sqrt(x):
    """Square root."""
    return ca.sqrt(x) if is_symbolic(x) else np.sqrt(x)


def tanh(x):
    """Hyperbolic tangent."""
    return ca.tanh(x) if is_symbolic(x) else np.tanh(x)


def fabs(x):
    """Absolute value."""
    return ca.fabs(x) if is_symbolic(x) else np.abs(x)


def sign(x):
    """Sign (-1, 0, +1)."""
    return ca.sign(x) if is_symbolic(x) else np.sign(x)


def fmax(a, b):
    """Elementwise maximum."""
    return ca.fmax(a, b) if is_symbolic(a, b) else np.maximum(a, b)


def fmin(a, b):
    """Elementwise minimum."""
    return ca.fmin(a, b) if is_symbolic(a, b) else np.minimum(a, b)


def floor(x):
    """Round towards minus infinity."""
    return ca.floor(x) if is_symbolic(x) else np.floor(x)


def clip(x, low, high):
    """Clamp ``x`` to ``[low, high]``."""
    return fmin(fmax(x, low), high)
