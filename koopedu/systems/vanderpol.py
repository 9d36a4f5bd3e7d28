"""Van der Pol oscillator with input, as in Korda and Mezic (2018), the thesis's [23].

    x1' = 2 x2
    x2' = -0.8 x1 + 2 x2 - 10 x1^2 x2 - u

This is the form of Korda and Mezic's published code (their Van der Pol example:
sampling time 0.01 s, inputs uniform on [-1, 1]).
"""

from __future__ import annotations

from . import ops
from .base import ControlSystem

__all__ = ["VanDerPol"]


class VanDerPol(ControlSystem):
    """Forced Van der Pol oscillator of Korda and Mezic (2018), state [x1, x2], input u.

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> ke.VanDerPol().f(np.array([1.0, 0.5]), np.array([0.2]))
    array([ 1., -5.])
    """

    def __init__(self):
        super().__init__(self._vdp, n_states=2, n_inputs=1,
                         state_names=("x1", "x2"), input_names=("u",), name="VanDerPol")

    @staticmethod
    def _vdp(x, u):
        return ops.vstack([2.0 * x[1], -0.8 * x[0] + 2.0 * x[1] - 10.0 * x[0] ** 2 * x[1] - u[0]])
