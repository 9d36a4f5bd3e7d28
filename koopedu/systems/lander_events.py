"""Events inside a control period: flying a lander for one period (thesis 3.7).

A control period of a landing is long (0.5 s for the Koopman landing controller), and the
altitude need not be monotone inside it: at full thrust from [h, v, m] =
[0.05 m, -2 m/s, 50 t] the vehicle crosses h = 0 near 0.03 s and is back at +1.27 m at
0.5 s, so a test of the altitude at the ends of the period misses the touchdown. Here the
period is cut into equal RK4 sub-steps of at most ``lander.max_substep`` seconds (0.1 s by
default), and in each sub-step the first ground contact is located by root finding on the
RK4 solution as a function of the step length, s -> RK4(x, u, s L), s in [0, 1]:

- the altitude changes sign over the sub-step (or the sub-step starts on the ground,
  descending): the root of h on [0, 1];
- both ends are above ground but the vertical velocity goes from negative to positive:
  the altitude has a minimum inside; find it (root of v_h), and if it is at or below
  ground, the root of h before it.

A crossing is missed only if the vertical velocity changes sign twice inside one
sub-step, which needs the vertical acceleration to change sign inside it too; with the
thrust held over the period that happens only near hover (acceleration near 0), where the
altitude barely moves. The empty-tank instant (the mass is monotone) is found the same way
on the sub-step where m crosses m_dry; the rest of the period is flown with zero thrust.

Why RK4 sub-steps rather than an adaptive integrator with event detection
(``scipy.integrate.solve_ivp``): solve_ivp tests the sign of an event function at the
ends of its own steps, which on these smooth paths are long, so it misses the same dips
unless its steps are limited; the RK4 sub-steps with the velocity test do not, and cost
a fixed number of right-hand-side calls per period (four per sub-step, plus the root
finds of a period with an event). With the default 0.1 s sub-steps, a property test
checks the touchdown instant against a DOP853 reference (rtol 1e-12) to 1e-6 s and the
state at the end of a period to rtol 1e-8, atol 1e-6; ``benchmarks/lander_events.py`` measures the
missed touchdowns, the errors and the time per period of each way (table in
``benchmarks/results/lander_events.md``).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from .base import rk4_step

__all__ = ["advance", "first_ground_contact"]

_XTOL = 1e-14   # root-finding tolerance on the sub-step fraction s


def _rk(lander, x0, u, h) -> np.ndarray:
    return np.asarray(rk4_step(lander._rhs, x0, u, h), dtype=float).reshape(x0.shape)


def first_ground_contact(lander, x, u, L: float, x_end: np.ndarray | None = None):
    """Fraction s in [0, 1] of the RK4 sub-step (x, u, L) at which the altitude first
    reaches 0, or None if it stays above ground.

    Parameters
    ----------
    lander : Lander
    x : array, shape (n,)
        State at the start of the sub-step (altitude >= 0).
    u : array, shape (m,)
        Thrust held over the sub-step, N.
    L : float
        Sub-step length, s.
    x_end : array, shape (n,), optional
        RK4(x, u, L), if already computed.
    """
    ih, iv = lander._h, lander._vel[-1]
    if x_end is None:
        x_end = _rk(lander, x, u, L)

    def h(s):
        return _rk(lander, x, u, s * L)[ih] if s > 0 else x[ih]

    def v(s):
        return _rk(lander, x, u, s * L)[iv] if s > 0 else x[iv]

    h0, h1, v0, v1 = x[ih], x_end[ih], x[iv], x_end[iv]
    if h0 <= 0.0:                                  # on the ground at the start
        if v0 < 0.0 or (v0 == 0.0 and h1 <= 0.0):
            return 0.0
        if v0 > 0.0 and v1 < 0.0 and h1 <= 0.0:   # lifts off and comes back down
            s_top = brentq(v, 0.0, 1.0, xtol=_XTOL)
            return brentq(h, s_top, 1.0, xtol=_XTOL)
        return None
    if h1 <= 0.0:
        return brentq(h, 0.0, 1.0, xtol=_XTOL)
    if v0 < 0.0 < v1:                              # a minimum of the altitude inside
        s_low = brentq(v, 0.0, 1.0, xtol=_XTOL)
        if h(s_low) <= 0.0:
            return brentq(h, 0.0, s_low, xtol=_XTOL)
    return None


def advance(lander, x: np.ndarray, cmd: np.ndarray, dt: float):
    """Fly thrust ``cmd`` (already saturated) for one period ``dt`` from x; see
    :meth:`Lander.advance` for the returned (x_next, tau, u_applied, event)."""
    m_dry = lander.params.m_dry
    zero = np.zeros(lander.n_inputs)
    thrust = zero if x[-1] <= m_dry else cmd
    event = None
    flown, impulse = 0.0, np.zeros(lander.n_inputs)
    while flown < dt * (1.0 - 1e-12):
        left = dt - flown
        n_sub = max(1, int(np.ceil(left / lander.max_substep - 1e-9)))
        L = left / n_sub
        x_new = _rk(lander, x, thrust, L)
        dries = thrust is not zero and x_new[-1] < m_dry
        if dries:                                  # the tank runs dry inside this sub-step
            s = brentq(lambda th, x=x, T=thrust, L=L: _rk(lander, x, T, th * L)[-1] - m_dry,
                       0.0, 1.0, xtol=_XTOL)
            L = s * L
            x_new = _rk(lander, x, thrust, L) if L > 0 else x.copy()
        s_td = first_ground_contact(lander, x, thrust, L, x_new) if L > 0 else None
        if s_td is not None:
            x_td = _rk(lander, x, thrust, s_td * L) if s_td > 0 else x.copy()
            x_td[lander._h] = 0.0
            flown += s_td * L
            impulse += thrust * s_td * L
            return x_td, flown, impulse / flown if flown > 0 else thrust.copy(), "touchdown"
        if dries:
            x_new[-1] = m_dry                      # round-off at the split
            event, thrust_now, thrust = "empty_tank", thrust, zero
            impulse += thrust_now * L
        else:
            impulse += thrust * L
        x = x_new
        flown += L
    return x, dt, impulse / dt, event
