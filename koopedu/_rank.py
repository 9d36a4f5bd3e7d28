"""The truncation rank of a thin SVD, shared by :func:`koopedu.dmd` and :func:`koopedu.dmdc`.

Four ways to say how many singular values s_1 >= s_2 >= ... >= s_q of an (n, K) matrix
(q = min(n, K)) to keep:

- ``None``: the numerical rank, every s_i > tol * s_1;
- an int r >= 1: the r leading ones;
- a float in (0, 1): the energy fraction, the smallest r with
  sum_{i <= r} s_i^2 >= fraction * sum_i s_i^2;
- ``"optimal"``: the optimal hard threshold for a low-rank matrix in white noise of
  unknown level (Gavish and Donoho 2014, "The optimal hard threshold for singular values
  is 4/sqrt(3)", IEEE Trans. Inf. Theory 60(8):5040-5053, with the approximation of
  omega(beta) they give): keep s_i > omega(beta) * median(s), with the aspect ratio
  beta = q / max(n, K) in (0, 1] and

      omega(beta) ~ 0.56 beta^3 - 0.95 beta^2 + 1.82 beta + 1.43

  (omega(1) ~ 2.86 for a square matrix; 1.43 + 1.82 beta as beta -> 0).
"""

from __future__ import annotations

import numpy as np

from ._arguments import check_int

__all__ = ["RANK_CHOICES", "choose_rank", "optimal_threshold"]

RANK_CHOICES = "None, an int >= 1, a float in (0, 1) (an energy fraction) or 'optimal'"


def optimal_threshold(s, shape) -> float:
    """Gavish and Donoho's (2014) hard threshold omega(beta) * median(s) for the singular
    values ``s`` (all q = min(n, K) of them) of a matrix of ``shape`` (n, K), noise level
    unknown."""
    s = np.asarray(s, dtype=float)
    n, K = shape
    beta = min(n, K) / max(n, K)
    omega = 0.56 * beta**3 - 0.95 * beta**2 + 1.82 * beta + 1.43
    return float(omega * np.median(s))


def choose_rank(s, shape, rank, tol: float, *, name: str = "rank", matrix: str = "X") -> int:
    """The number r >= 1 of leading singular values to keep.

    Parameters
    ----------
    s : array, shape (min(n, K),)
        All singular values of the (n, K) matrix, in decreasing order.
    shape : (int, int)
        (n, K), the matrix's shape (the aspect ratio of the optimal threshold).
    rank : None, int, float in (0, 1) or "optimal"
        The rule (module docstring).
    tol : float
        Relative cut-off of the numerical rank (``rank=None``).
    name, matrix : str
        The names of the rank argument and of the matrix, in error messages.

    Raises
    ------
    ValueError
        ``rank`` is none of the four, exceeds min(n, K), or keeps no nonzero singular value.
    """
    s = np.asarray(s, dtype=float)
    if s.size == 0 or s[0] == 0:
        raise ValueError(f"`{matrix}` is zero: `{name}` can keep no singular value")
    if rank is None:
        r = int(np.sum(s > tol * s[0]))
    elif isinstance(rank, str):
        if rank != "optimal":
            raise ValueError(f"`{name}` must be {RANK_CHOICES}, got {rank!r}")
        r = int(np.sum(s > optimal_threshold(s, shape)))
        if r == 0:
            raise ValueError(f"`{name}`='optimal' keeps no singular value: every one is "
                             f"below the noise threshold {optimal_threshold(s, shape):.3g}")
    elif isinstance(rank, (float, np.floating)) and 0.0 < float(rank) < 1.0:
        energy = np.cumsum(s**2) / np.sum(s**2)
        r = min(int(np.searchsorted(energy, float(rank))) + 1, s.size)
    else:
        try:
            r = check_int(rank, name, minimum=1)
        except (TypeError, ValueError, OverflowError):
            raise ValueError(f"`{name}` must be {RANK_CHOICES}, got {rank!r}") from None
        if r > s.size:
            raise ValueError(f"`{name}` = {r} exceeds min(n, K) = {s.size}")
    if r == 0 or s[r - 1] == 0:
        raise ValueError(f"`{name}` keeps a zero singular value")
    return r
