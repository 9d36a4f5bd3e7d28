"""A second vehicle for the landing controller: a Mars lander that must divert.

The vehicle is the one of Acikmese and Ploen (2007, Section 5): six engines of 3100 N
canted by 27 deg (so T_bar = 6 x 3100 cos 27 deg = 16.57 kN along the axis), throttled
between 30 % and 80 % of T_bar, Isp 225 s, 1905 kg wet; their dry mass is not what we
take: here m_dry = 1505 kg (400 kg of propellant). Mars: g = 3.7114 m/s^2, radius
3389.5 km, no atmosphere (rho0 = 0). The start is their divert case in the plane:
1500 m up, 2000 m downrange of the pad, moving at 100 m/s *away* from it and descending
at 75 m/s, so the vehicle must turn around.
"""

from __future__ import annotations

import numpy as np

from ..systems.lander import LanderParams, PlanarLander

__all__ = ["mars_params", "mars_lander", "mars_divert_state", "MARS_PAD"]

#: Downrange of the pad of :func:`mars_divert_state`, m.
MARS_PAD = 0.0


def mars_params() -> LanderParams:
    """The Mars lander of Acikmese and Ploen (2007) as :class:`~koopedu.LanderParams`
    (SI units; m_dry = 1505 kg chosen here)."""
    t_bar = 6 * 3100.0 * np.cos(np.deg2rad(27.0))
    return LanderParams(m0=1905.0, m_dry=1505.0, isp=225.0, g0=9.807, thrust_min=0.3 * t_bar,
                        thrust_max=0.8 * t_bar, rho0=0.0, g=3.7114, planet_radius=3.3895e6)


def mars_lander() -> PlanarLander:
    """:class:`~koopedu.PlanarLander` with :func:`mars_params`."""
    return PlanarLander(mars_params())


def mars_divert_state(lander: PlanarLander | None = None) -> np.ndarray:
    """Start [x, h, v_x, v_h, m] = [2000 m, 1500 m, +100 m/s, -75 m/s, m0]: 2 km from the pad
    (:data:`MARS_PAD`) and moving away from it."""
    lander = mars_lander() if lander is None else lander
    return lander.check_state(np.array([2000.0, 1500.0, 100.0, -75.0, lander.params.m0]), "x0")
