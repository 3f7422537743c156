"""Argument checks shared by the public boundary of every module.

Each helper raises a typed error from :mod:`redundancy.errors` that names the argument, what
was wrong with it and what would be valid. Internal hot paths call them once at construction
or once per public call, never inside inner loops.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np

from .errors import InvalidInputError, UnknownChoiceError, UnknownOptionError


def as_vector(name: str, value: object, size: int | None = None) -> np.ndarray:
    """Return ``value`` as a finite float vector, checking its length.

    Args:
        name: Argument name used in the error message.
        value: Anything ``np.asarray`` accepts.
        size: Required length, or ``None`` for any length.

    Raises:
        InvalidInputError: Wrong number of dimensions, wrong length, or a NaN/inf entry.
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.ndim == 1:
        array = value  # fast path for hot loops: no copy, no conversion
    else:
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(name, f"cannot be read as a float array ({exc})") from None
    if array.ndim != 1:
        raise InvalidInputError(name, f"expected a 1-D array, got shape {array.shape}")
    if size is not None and array.shape[0] != size:
        raise InvalidInputError(name, f"expected shape ({size},), got {array.shape}")
    if array.shape[0] <= 8:
        finite = all(map(math.isfinite, array.tolist()))
    else:
        finite = bool(np.isfinite(array).all())
    if not finite:
        raise InvalidInputError(name, f"has non-finite entries: {array}")
    return array


def as_batch(name: str, value: object, width: int) -> np.ndarray:
    """Return ``value`` as a finite ``(B, width)`` float array.

    Raises:
        InvalidInputError: Not two-dimensional, wrong width, or a NaN/inf entry.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, f"cannot be read as a float array ({exc})") from None
    if array.ndim != 2 or array.shape[1] != width:
        raise InvalidInputError(name, f"expected shape (B, {width}), got {array.shape}")
    if not np.all(np.isfinite(array)):
        bad = np.argwhere(~np.isfinite(array))[0]
        raise InvalidInputError(name, f"has non-finite entries (first at index {tuple(bad)})")
    return array


def as_matrix(name: str, value: object, shape: tuple[int | None, int | None]) -> np.ndarray:
    """Return ``value`` as a finite 2-D float array of the given shape (``None``: any)."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, f"cannot be read as a float array ({exc})") from None
    if array.ndim != 2 or any(
        s is not None and s != a for s, a in zip(shape, array.shape, strict=True)
    ):
        wanted = tuple("any" if s is None else s for s in shape)
        raise InvalidInputError(name, f"expected shape {wanted}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidInputError(name, "has non-finite entries")
    return array


def as_scalar(
    name: str,
    value: object,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    low: float | None = None,
    high: float | None = None,
) -> float:
    """Return ``value`` as a finite float, optionally checking its sign or range.

    Raises:
        InvalidInputError: Not a real number, non-finite, or outside the asked range.
    """
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError(name, f"expected a real number, got {value!r}") from None
    if not np.isfinite(number):
        raise InvalidInputError(name, f"must be finite, got {number}")
    if positive and number <= 0.0:
        raise InvalidInputError(name, f"must be > 0, got {number}")
    if nonnegative and number < 0.0:
        raise InvalidInputError(name, f"must be >= 0, got {number}")
    if low is not None and number < low:
        raise InvalidInputError(name, f"must be >= {low}, got {number}")
    if high is not None and number > high:
        raise InvalidInputError(name, f"must be <= {high}, got {number}")
    return number


def check_bounds(name: str, lower: np.ndarray, upper: np.ndarray) -> None:
    """Check that ``lower <= upper`` element-wise.

    Raises:
        InvalidInputError: Some lower bound exceeds its upper bound.
    """
    bad = np.flatnonzero(lower > upper)
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(
            name, f"lower bound {lower[i]} exceeds upper bound {upper[i]} at index {i}"
        )


def check_options(function: str, options: Mapping[str, object], valid: Iterable[str]) -> None:
    """Reject keyword arguments not in ``valid``.

    Raises:
        UnknownOptionError: Some key of ``options`` is not valid.
    """
    valid = set(valid)
    unknown = set(options) - valid
    if unknown:
        raise UnknownOptionError(function, unknown, valid)


def check_choice(kind: str, name: object, choices: Iterable[str], hint: str = "") -> str:
    """Return ``name`` if it is one of ``choices``.

    Raises:
        UnknownChoiceError: ``name`` is not a valid choice.
    """
    choices = list(choices)
    if not isinstance(name, str) or name not in choices:
        raise UnknownChoiceError(kind, name, choices, hint)
    return name
