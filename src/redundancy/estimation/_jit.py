"""Optional numba compilation of the estimators' hot loops: one source, pure Python without it.

:func:`njit` compiles a function with ``numba.njit(cache=True)`` when numba is installed and
``REDUNDANCY_DISABLE_JIT`` is not set (numba's own ``NUMBA_DISABLE_JIT=1`` works too); otherwise
the function runs as written, in pure Python on numpy arrays, with the same results (slower).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import TypeVar

F = TypeVar("F", bound=Callable[..., object])

try:  # pragma: no cover - depends on the environment
    if os.environ.get("REDUNDANCY_DISABLE_JIT"):
        raise ImportError("disabled by REDUNDANCY_DISABLE_JIT")
    import numba as _numba

    ENABLED = True
except ImportError:  # pragma: no cover
    _numba = None
    ENABLED = False


def njit(function: F) -> F:
    """Compile ``function`` with numba (``cache=True``) when available, else return it unchanged."""
    if _numba is None:
        return function
    return _numba.njit(cache=True, fastmath=False)(function)  # type: ignore[return-value]
