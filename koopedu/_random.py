"""The one seed helper of the library: every random draw in koopedu goes through it.

It sits at the bottom of the package (it imports nothing from koopedu), so that any
module, from :mod:`koopedu.lifting` to :mod:`koopedu.landing`, can take a ``seed``
argument without importing the modules above it.
"""

from __future__ import annotations

import numbers

import numpy as np

__all__ = ["rng_from"]


def rng_from(seed=None, name: str = "seed") -> np.random.Generator:
    """A ``numpy.random.Generator`` from a seed.

    Parameters
    ----------
    seed : None, int, numpy.random.SeedSequence or numpy.random.Generator
        None draws fresh entropy (a different result on every call); an integer >= 0 or a
        SeedSequence gives a reproducible stream; a Generator is returned as it is, so a
        caller can thread one generator through several draws.
    name : str
        The argument's name in the caller, used in the error message.

    Raises
    ------
    ValueError
        If ``seed`` is none of the above (a float, a string, a negative integer).

    Examples
    --------
    >>> rng_from(0).integers(10, size=3).tolist() == rng_from(0).integers(10, size=3).tolist()
    True
    >>> g = np.random.default_rng(1); rng_from(g) is g
    True
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None or isinstance(seed, np.random.SeedSequence):
        return np.random.default_rng(seed)
    if isinstance(seed, numbers.Integral) and not isinstance(seed, bool):
        if seed < 0:
            raise ValueError(f"`{name}` must be a non-negative integer, got {seed}")
        return np.random.default_rng(int(seed))
    raise ValueError(f"`{name}` must be None, a non-negative integer or a "
                     f"numpy.random.Generator, got {type(seed).__name__} {seed!r}")
