"""Math functions that work on numpy arrays and on CasADi symbols alike.

A model's right-hand side ``f(x, u)`` is written once with these functions and is then
evaluated two ways: on numpy arrays (vectorized over columns, for simulation and data)
and on CasADi symbols (for nonlinear MPC and exact Jacobians). For example::

    from koopedu.systems import ops

    def f(x, u):
        return ops.vstack([x[1], -ops.sin(x[0]) + u[0]])

``x[i]`` is a row (shape ``(K,)``) for numpy input and a scalar expression for CasADi.
"""

from __future__ import annotations

import numpy as np

try:  # CasADi is a hard dependency, but keep numpy-only use importable without it.
    import casadi as ca

    _CASADI_TYPES: tuple = (ca.SX, ca.MX, ca.DM)
except ImportError:  # pragma: no cover
    ca = None
    _CASADI_TYPES = ()

__all__ = ["is_symbolic", "sin", "cos", "tan", "exp", "log", "sqrt", "tanh", "arctan2",
           "vstack", "fmax", "fmin"]


def is_symbolic(*args) -> bool:
    """True if any argument is a CasADi SX, MX or DM object."""
    return any(isinstance(a, _CASADI_TYPES) for a in args)


def _unary(np_fun, ca_name):
    def fun(a):
        if is_symbolic(a):
            return getattr(ca, ca_name)(a)
        return np_fun(a)

    fun.__name__ = ca_name
    fun.__doc__ = f"``{np_fun.__name__}`` for numpy, ``casadi.{ca_name}`` for CasADi."
    return fun


sin = _unary(np.sin, "sin")
cos = _unary(np.cos, "cos")
tan = _unary(np.tan, "tan")
exp = _unary(np.exp, "exp")
log = _unary(np.log, "log")
sqrt = _unary(np.sqrt, "sqrt")
tanh = _unary(np.tanh, "tanh")


def arctan2(y, x):
    """Four-quadrant arctangent for numpy and CasADi."""
    if is_symbolic(y, x):
        return ca.atan2(y, x)
    return np.arctan2(y, x)


def fmax(a, b):
    """Elementwise maximum for numpy and CasADi."""
    if is_symbolic(a, b):
        return ca.fmax(a, b)
    return np.maximum(a, b)


def fmin(a, b):
    """Elementwise minimum for numpy and CasADi."""
    if is_symbolic(a, b):
        return ca.fmin(a, b)
    return np.minimum(a, b)


def vstack(rows):
    """Stack the rows of a right-hand side: ``(n, K)`` for numpy, an ``(n, 1)`` column for CasADi.

    Scalar rows (constants) are broadcast against the array rows.
    """
    if is_symbolic(*rows):
        return ca.vertcat(*rows)
    arrays = np.broadcast_arrays(*[np.asarray(r, dtype=float) for r in rows])
    return np.stack(arrays, axis=0)
