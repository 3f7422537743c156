"""Velocity-level redundancy resolution: pinv, dls, condition and their QP forms with limits.

``from redundancy.resolvers import ...`` gives the public API: :func:`available_methods`,
:func:`available_backends`, :func:`resolve`, :func:`make_resolver`, :func:`resolve_batch`,
:class:`Resolution`, :class:`Status` and :class:`Resolver`.
"""

from __future__ import annotations

from ..backends import available_backends
from .batch import resolve_batch
from .registry import available_methods
from .resolver import Resolver, make_resolver, resolve
from .result import Resolution, Status

__all__ = [
    "Resolution",
    "Resolver",
    "Status",
    "available_backends",
    "available_methods",
    "make_resolver",
    "resolve",
    "resolve_batch",
]
