"""Argument checks shared by the figures: a wrong argument is a ``ValueError`` naming it,
raised before matplotlib sees it (whose own errors name no argument)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

__all__ = ["labelled", "vector"]


def labelled(value, name: str, what: str, *, allow_empty: bool = False) -> dict:
    """``value`` as a dict label -> data, raising unless it is a mapping (non-empty unless
    ``allow_empty``); ``what`` says what the values are, for the message."""
    if not isinstance(value, Mapping):
        raise ValueError(f"`{name}` must be a dict of label -> {what}, got "
                         f"{type(value).__name__}")
    if not value and not allow_empty:
        raise ValueError(f"`{name}` must hold at least one {what}")
    return dict(value)


def vector(value, name: str, size: int | None = None) -> np.ndarray:
    """``value`` as a 1-D float array (NaN allowed: not measured, diverged), of ``size``
    entries if given."""
    arr = np.asarray(value, dtype=float).reshape(-1)
    if size is not None and arr.size != size:
        raise ValueError(f"`{name}` must have {size} entries, found {arr.size}")
    return arr
