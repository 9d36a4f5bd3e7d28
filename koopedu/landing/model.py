"""Training data and the fitted Koopman model of a lander (thesis 3.7, (2.30), (2.37)).

The predictor z+ = A z + B u (2.7) on z = psi(xi) (:class:`~koopedu.landing.lift.LanderLift`)
is fitted by EDMD (:func:`koopedu.edmd`, (2.37)) from data of the true nonlinear model
under random thrust histories over a landing envelope (:func:`landing_data`,
:func:`fit_landing_model`).
"""

from __future__ import annotations

import numpy as np

from .._random import rng_from
from .._validation import check_int, check_positive
from ..data import Snapshots
from ..edmd import KoopmanPredictor, edmd
from .lift import LanderLift, _check_lander, _dim, log_mass_state

__all__ = ["landing_envelope", "landing_data", "fit_landing_model"]


def landing_envelope(lander) -> dict:
    """Default box of initial states for the training data (SI units).

    Altitude 0..3500 m, speed 0..320 m/s, flight-path angle -115..-45 deg (planar; the
    vertical lander uses vertical velocities -320..+20 m/s), mass m_dry..m0.
    """
    _check_lander(lander)
    p = lander.params
    env = {"altitude": (0.0, 3500.0), "mass": (p.m_dry, p.m0)}
    if _dim(lander) == 2:
        env.update(speed=(0.0, 320.0), flight_path_angle_deg=(-115.0, -45.0),
                   downrange=(-300.0, 1300.0))
    else:
        env.update(velocity=(-320.0, 20.0))
    return env


def landing_data(lander, *, n_traj: int = 400, n_steps: int = 12, dt: float = 0.5,
                 seed=0, envelope: dict | None = None) -> Snapshots:
    """Snapshots of the true lander model under random thrust histories (2.30).

    Each of ``n_traj`` trajectories starts at a state drawn uniformly from ``envelope``
    (:func:`landing_envelope`) and flies ``n_steps`` control periods of length ``dt``
    with a random thrust held over each period: magnitude uniform in
    [thrust_min, thrust_max]; direction (planar) within +-35 deg of retrograde (or of the
    vertical at low speed). The states are stored in the controller's coordinates
    xi = [r, v, ln m] and the inputs as u = [a; sigma] with a = T / m (thrust acceleration at
    the start of the period, m/s^2) and sigma = |a|.

    Parameters
    ----------
    lander : VerticalLander or PlanarLander
        The true (nonlinear) model, integrated by RK4 over each period.
    n_traj, n_steps : int
    dt : float
        Control period, s.
    seed : int or numpy.random.Generator
    envelope : dict, optional
        Ranges as in :func:`landing_envelope` (missing keys take the defaults).

    Returns
    -------
    Snapshots
        X, Y of shape (2d+1, n_traj n_steps), U of shape (d+1, n_traj n_steps), ``dt``.
    """
    lander = _check_lander(lander)
    n_traj = check_int(n_traj, "n_traj", minimum=1)
    n_steps = check_int(n_steps, "n_steps", minimum=1)
    dt = check_positive(dt, "dt")
    env = landing_envelope(lander)
    if envelope is not None:
        if not isinstance(envelope, dict):
            raise ValueError(f"`envelope` must be a dict of (low, high) ranges, got "
                             f"{type(envelope).__name__}")
        bad = sorted(set(envelope) - set(env))
        if bad:
            raise ValueError(f"unknown `envelope` key(s) {bad}; valid keys are {sorted(env)}")
        env.update(envelope)
    rng = rng_from(seed)
    p = lander.params
    d = _dim(lander)

    def draw(key):
        lo, hi = env[key]
        return rng.uniform(lo, hi, n_traj)

    h, m = draw("altitude"), draw("mass")
    if d == 2:
        V, gam, s = draw("speed"), np.deg2rad(draw("flight_path_angle_deg")), draw("downrange")
        x = np.vstack([s, h, V * np.cos(gam), V * np.sin(gam), m])
    else:
        x = np.vstack([h, draw("velocity"), m])
    X, Y, U = [], [], []
    for _ in range(n_steps):
        mag = rng.uniform(p.thrust_min, p.thrust_max, n_traj)
        if d == 2:
            v = x[2:4]
            speed = np.hypot(v[0], v[1])
            retro = np.where(speed > 5.0, np.arctan2(-v[1], -v[0]), 0.5 * np.pi)
            ang = retro + np.deg2rad(rng.uniform(-35.0, 35.0, n_traj))
            T = mag * np.vstack([np.cos(ang), np.sin(ang)])
        else:
            T = mag[None, :]
        a = T / x[-1]
        x_next = lander.step(x, T, dt)
        X.append(log_mass_state(x))
        Y.append(log_mass_state(x_next))
        U.append(np.vstack([a, np.sqrt(np.sum(a * a, axis=0))]))
        x = x_next
    order = lambda L: np.stack(L, axis=2).reshape(L[0].shape[0], -1)  # noqa: E731
    return Snapshots(order(X), order(Y), order(U), dt=dt, n_traj=n_traj, n_steps=n_steps)


def fit_landing_model(lander, *, dt: float = 0.5, n_traj: int = 400, n_steps: int = 12,
                      seed=0, ridge: float = 1e-8) -> KoopmanPredictor:
    """Data (:func:`landing_data`) + lift (:class:`LanderLift`) + EDMD (2.37) in one call.

    Returns
    -------
    KoopmanPredictor
        z+ = A z + B u on z = psi(xi) (N = 10 planar, 7 vertical), u = [a; sigma], with
        ``model.dt = dt``. A fit takes well under a second.
    """
    data = landing_data(lander, n_traj=n_traj, n_steps=n_steps, dt=dt, seed=seed)
    return edmd(data, LanderLift(lander), ridge=ridge)

