"""Argument checks shared by the estimators.

The estimators accept non-finite samples (sensor dropouts) in their signals and bridge them, so
they need a signal check that allows NaN but still rejects wrong shapes and non-numeric data;
:func:`redundancy._validation.as_vector` rejects NaN and is used for everything else.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from .._validation import as_scalar, check_options
from ..errors import InvalidInputError


def check_dt(dt: object) -> float:
    """Return the sample period ``dt`` [s] as a float, rejecting ``dt <= 0`` and non-finite values.

    Raises:
        InvalidInputError: ``dt`` is not a finite positive number.
    """
    return as_scalar("dt", dt, positive=True)


def reject_unknown(function: str, unknown: Mapping[str, object], valid: Iterable[str]) -> None:
    """Raise :class:`~redundancy.errors.UnknownOptionError` when ``unknown`` is not empty."""
    if unknown:
        check_options(function, unknown, valid)


def as_signal(name: str, value: object, width: int | None = None) -> np.ndarray:
    """Return a sampled signal as a float array that may hold NaN (dropouts).

    Args:
        name: Argument name used in error messages.
        value: ``(N,)`` samples when ``width`` is ``None``, else ``(N, width)``.
        width: Number of channels per sample, or ``None`` for a scalar signal.

    Raises:
        InvalidInputError: Not numeric or of the wrong shape.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, f"cannot be read as a float array ({exc})") from None
    if width is None:
        if array.ndim != 1:
            raise InvalidInputError(name, f"expected shape (N,), got {array.shape}")
    elif array.ndim != 2 or array.shape[1] != width:
        raise InvalidInputError(name, f"expected shape (N, {width}), got {array.shape}")
    return array


def as_sample(name: str, value: object, width: int) -> tuple[float, ...]:
    """Return one multi-channel sample as a tuple of Python floats (NaN allowed).

    Raises:
        InvalidInputError: Not numeric or not of length ``width``.
    """
    if type(value) is np.ndarray and value.shape == (width,):
        return tuple(value.tolist())
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, f"cannot be read as a float array ({exc})") from None
    if array.shape != (width,):
        raise InvalidInputError(name, f"expected shape ({width},), got {array.shape}")
    return tuple(array.tolist())


def as_number(name: str, value: object) -> float:
    """Return one scalar sample as a Python float (NaN allowed).

    Raises:
        InvalidInputError: Not a real number.
    """
    if type(value) is float:
        return value
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError(name, f"expected a real number, got {value!r}") from None
