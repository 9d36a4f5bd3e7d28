"""The DC motor of Korda and Mezic (2018), section 8.2, in the authors' published scaling.

A DC motor whose field voltage is the input (a bilinear system, Daniel-Berhe and
Unbehauen 1998, Eq. (9)), with current i (A), angular speed w (rad/s) and input v (V):

    La di/dt = -Ra i - km w v + ua
    J  dw/dt = -B w + km i v - tau_l

with La = 0.314 H, Ra = 12.345 Ohm, km = 0.253, J = 0.00441 kg m^2, B = 0.00732,
tau_l = 1.47 N m, ua = 60 V. Korda and Mezic's code scales the states and the input to
about [-1, 1]: x1 = i / 10, x2 = w / 100, u = v / 4, so that

    x1' = ua / (10 La) - (Ra / La) x1 - (40 km / La) x2 u
    x2' = -tau_l / (100 J) - (B / J) x2 + (0.4 km / J) x1 u

(19.108 - 39.315 x1 - 32.229 x2 u and -3.333 - 1.660 x2 + 22.948 x1 u), sampled at
Ts = 0.01 s; the measured output is y = x2 (the scaled speed), the input bound |u| <= 1.
The authors integrate with an RK4 whose last stage uses k1 instead of k3; koopedu's
:meth:`ControlSystem.step` uses the classical scheme (the difference at Ts = 0.01 s is
below 1e-5 per step on the data's range).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._arguments import check_nonnegative, check_positive
from . import ops
from .base import ControlSystem

__all__ = ["DCMotor", "DCMotorParams"]

#: Parameters that divide (the rest may be 0: no friction, no load, no armature voltage).
_POSITIVE = ("La", "J", "current_scale", "speed_scale", "input_scale")


@dataclass(frozen=True)
class DCMotorParams:
    """Physical parameters of the motor (Daniel-Berhe and Unbehauen 1998; Korda and
    Mezic 2018, section 8.2), SI units."""

    La: float = 0.314      # armature inductance, H
    Ra: float = 12.345     # armature resistance, Ohm
    km: float = 0.253      # motor constant, N m / A (= V s / rad)
    J: float = 0.00441     # rotor inertia, kg m^2
    B: float = 0.00732     # viscous friction, N m s / rad
    tau_l: float = 1.47    # load torque, N m
    ua: float = 60.0       # armature voltage, V

    #: the authors' scaling: x1 = current / 10, x2 = speed / 100, u = input / 4
    current_scale: float = 10.0
    speed_scale: float = 100.0
    input_scale: float = 4.0

    def __post_init__(self):
        for name in self.__dataclass_fields__:       # floats of the caller's numbers
            check = check_positive if name in _POSITIVE else check_nonnegative
            object.__setattr__(self, name, check(getattr(self, name), name))


class DCMotor(ControlSystem):
    """Korda and Mezic's (2018, section 8.2) DC motor, scaled: state [x1, x2] =
    [current / 10, speed / 100], input u = field voltage / 4, measured output y = x2.

    Parameters
    ----------
    params : DCMotorParams, optional

    Attributes
    ----------
    output_rows : tuple of int
        (1,): the measured output y = x2 is the state's second row (``Cy = [0 1]`` in the
        authors' code); pass it as ``closed_loop(..., measure=motor.output_rows)``.

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> ke.DCMotor().f(np.zeros(2), np.zeros(1)).round(3)
    array([19.108, -3.333])
    """

    output_rows = (1,)

    def __init__(self, params: DCMotorParams | None = None):
        self.params = DCMotorParams() if params is None else params
        if not isinstance(self.params, DCMotorParams):
            raise TypeError(f"`params` must be a DCMotorParams, got {type(params).__name__}")
        p = self.params
        si, sw, su = p.current_scale, p.speed_scale, p.input_scale
        self._c = (p.ua / (si * p.La), p.Ra / p.La, p.km * sw * su / (si * p.La),
                   p.tau_l / (sw * p.J), p.B / p.J, p.km * si * su / (sw * p.J))
        super().__init__(self._motor, n_states=2, n_inputs=1,
                         state_names=("current/10", "speed/100"), input_names=("voltage/4",),
                         name="DCMotor")

    def _motor(self, x, u):
        a0, a1, a2, b0, b1, b2 = self._c
        return ops.vstack([a0 - a1 * x[0] - a2 * x[1] * u[0],
                           -b0 - b1 * x[1] + b2 * x[0] * u[0]])

    def measure(self, x) -> np.ndarray:
        """The measured output y = x2 (scaled speed), shape (1,) for x (2,), (1, K) for (2, K)."""
        return np.asarray(x, float)[1:2]
