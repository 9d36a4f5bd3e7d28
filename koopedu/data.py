"""Snapshot data (2.30) and its collection from simulated trajectories (3.3-3.4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._arguments import ShapeError, as_array, check_int, check_positive, frozen
from ._random import rng_from

__all__ = ["Snapshots", "collect", "measurement_noise"]


@dataclass(frozen=True)
class Snapshots:
    """Snapshot matrices (2.30): ``Y[:, j]`` is the successor of ``X[:, j]`` under ``U[:, j]``.

    The snapshots own their data: X, Y and U are read-only copies of the arrays given, so
    the caller mutating those afterwards changes nothing, and the fields cannot be
    reassigned.

    Attributes
    ----------
    X : array, shape (n, K)
        States x_j.
    Y : array, shape (n, K)
        Successors x_j^+ = f(x_j, u_j).
    U : array, shape (m, K), optional
        Inputs u_j. m may be 0 (no inputs, EDMD without control): leaving U out (None)
        gives shape (0, K).
    dt : float or None
        Sampling time, s (> 0).
    n_traj, n_steps : int or None
        When collected from trajectories: the columns are ordered trajectory by trajectory,
        ``n_steps`` per trajectory. Both or neither; ``n_traj * n_steps`` must be K.
    delay : DelayEmbedding or None
        The layout of the states when they are delay states
        (:func:`koopedu.delay_snapshots` sets it; :func:`koopedu.edmd` passes it on to the
        predictor's ``info["delay"]``, so that an output-feedback controller can refuse
        a delay state built in another order).
    """

    X: np.ndarray
    Y: np.ndarray
    U: np.ndarray | None = None
    dt: float | None = None
    n_traj: int | None = None
    n_steps: int | None = None
    delay: object = None

    def __post_init__(self):
        put = object.__setattr__            # the dataclass is frozen once this returns
        X = frozen(self.X, "X", ndim=2)
        Y = frozen(self.Y, "Y", ndim=2)
        K = X.shape[1]
        U = frozen(np.zeros((0, K)) if self.U is None else self.U, "U", ndim=(1, 2))
        if U.ndim == 1:
            U = U[None, :]
        if Y.shape != X.shape:
            raise ShapeError(f"`Y` must have the shape of `X` {X.shape}, found {Y.shape}")
        if U.shape[1] != K:
            raise ShapeError(f"`U` must have {K} columns (one per snapshot), found {U.shape}")
        if self.dt is not None:
            put(self, "dt", check_positive(self.dt, "dt"))
        if (self.n_traj is None) != (self.n_steps is None):
            missing = "n_steps" if self.n_steps is None else "n_traj"
            raise ValueError(f"`n_traj` and `n_steps` go together: `{missing}` is missing")
        if self.n_traj is not None:
            n_traj = check_int(self.n_traj, "n_traj", minimum=1)
            n_steps = check_int(self.n_steps, "n_steps", minimum=1)
            if n_traj * n_steps != K:
                raise ValueError(f"`n_traj` * `n_steps` = {n_traj} * {n_steps} must equal the "
                                 f"number of snapshots, {K}")
            put(self, "n_traj", n_traj)
            put(self, "n_steps", n_steps)
        put(self, "X", X)
        put(self, "Y", Y)
        put(self, "U", U)

    @property
    def n_states(self) -> int:
        return self.X.shape[0]

    @property
    def n_inputs(self) -> int:
        return self.U.shape[0]

    @property
    def n_samples(self) -> int:
        return self.X.shape[1]

    def __len__(self) -> int:
        return self.n_samples

    def __repr__(self) -> str:
        return (f"Snapshots(n_states={self.n_states}, n_inputs={self.n_inputs}, "
                f"n_samples={self.n_samples}, dt={self.dt})")

    def trajectories(self) -> np.ndarray:
        """The states as trajectories, shape (n, n_traj, n_steps + 1)."""
        if self.n_traj is None or self.n_steps is None:
            raise ValueError("these snapshots were not collected as trajectories")
        Xt = self.X.reshape(self.n_states, self.n_traj, self.n_steps)
        last = self.Y.reshape(self.n_states, self.n_traj, self.n_steps)[:, :, -1:]
        return np.concatenate([Xt, last], axis=2)


def measurement_noise(X, sigma, *, seed=None) -> np.ndarray:
    """X + sigma * e with e standard normal (seeded): additive Gaussian measurement noise.

    The one noise model of koopedu: :func:`collect` with ``noise=sigma`` applies it to the
    sampled trajectories (once per sampled state, so that within a trajectory the noisy
    successor of a sample is the next noisy sample), and unit 01b applies it to measured
    trajectories directly.

    Parameters
    ----------
    X : array, shape (n, ...)
        States in rows (e.g. (n, K) snapshots or (n, n_traj, T + 1) trajectories).
    sigma : float or array of shape (n,)
        Standard deviation, one for all rows or one per row (state), in the states' units
        (finite, >= 0; 0 returns a copy of X).
    seed : int or numpy.random.Generator, optional

    Returns
    -------
    array, shape of X
        A new array; X is not modified.

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> Xn = ke.data.measurement_noise(np.zeros((2, 100_000)), [0.1, 2.0], seed=0)
    >>> Xn.std(axis=1).round(2)
    array([0.1, 2. ])
    """
    X = as_array(X, "X")
    sigma = as_array(sigma, "sigma", ndim=(0, 1), finite=False)
    if np.any(sigma < 0) or not np.all(np.isfinite(sigma)):
        raise ValueError(f"`sigma` must be a finite number or (n,) array >= 0, got {sigma}")
    if sigma.ndim == 1:
        if sigma.shape[0] != X.shape[0]:
            raise ShapeError(f"`sigma` must have one entry per row of X ({X.shape[0]}), "
                             f"found {sigma.shape}")
        sigma = sigma.reshape((-1,) + (1,) * (X.ndim - 1))
    if not np.any(sigma):
        return X.copy()
    return X + sigma * rng_from(seed).standard_normal(X.shape)


def collect(system, x0s, Us, dt: float, *, noise=0.0, seed=None) -> Snapshots:
    """Simulate K trajectories at once and arrange them as snapshots (2.30), (3.4).

    Parameters
    ----------
    system : ControlSystem or DiscreteSystem
        The plant (anything with ``n_states``, ``n_inputs`` and ``simulate(x0s, Us, dt)``;
        a bare function f(x, u) is refused with a ``ValueError``: wrap it as
        ``ke.ControlSystem(f, n_states, n_inputs)``).
    x0s : array, shape (n, K)
        Initial states, one column per trajectory (a single (n,) state is broadcast to
        every trajectory).
    Us : array, shape (m, K, T)
        Inputs per trajectory and step.
    dt : float
        Sampling time, s.
    noise : float or array of shape (n,)
        Standard deviation of additive Gaussian measurement noise on the states (their
        units), applied by :func:`measurement_noise` to the sampled trajectories, so that
        within a trajectory the noisy successor of a sample is the next noisy sample.
        0 (default) is noise-free.
    seed : int or numpy.random.Generator, optional
        Seed of the noise.

    Returns
    -------
    Snapshots
        ``X, Y`` of shape (n, K T) and ``U`` of shape (m, K T), trajectory by trajectory.

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> pend = ke.CartPendulum()
    >>> Us = ke.signals.sinusoids(20, 1000, 0.01, seed=0)
    >>> data = ke.collect(pend, np.array([0, 0, np.pi, 0.0]), Us, 0.01)
    >>> data.X.shape, data.U.shape
    ((4, 20000), (1, 20000))
    """
    if not all(hasattr(system, a) for a in ("n_states", "n_inputs", "simulate")):
        raise ValueError(
            f"`system` must be a koopedu system (with n_states, n_inputs and "
            f"simulate(x0s, Us, dt)), got {type(system).__name__}; wrap a right-hand side "
            "f(x, u) as ke.ControlSystem(f, n_states, n_inputs)")
    dt = check_positive(dt, "dt")
    Us = as_array(Us, "Us", ndim=3)
    m, K, T = Us.shape
    n = system.n_states
    if m != system.n_inputs:
        raise ShapeError(f"`Us` must have shape (m, K, T) with m = {system.n_inputs}, found {Us.shape}")
    x0s = as_array(x0s, "x0s", ndim=(1, 2))
    if x0s.ndim == 1:
        if x0s.shape[0] != n:
            raise ShapeError(f"`x0s` must have shape ({n}, K), found {x0s.shape}")
        x0s = np.repeat(x0s[:, None], K, axis=1)
    if x0s.shape != (n, K):
        raise ShapeError(f"`x0s` must have shape ({n}, {K}) to match `Us` {Us.shape}, found {x0s.shape}")
    Xtraj = system.simulate(x0s, Us, dt)  # (n, K, T+1)
    if not np.all(np.isfinite(Xtraj)):
        raise ValueError("the simulation diverged (NaN or inf in the states); reduce `dt` or "
                         "the input amplitude")
    if np.any(np.asarray(noise) != 0):
        try:
            Xtraj = measurement_noise(Xtraj, noise, seed=seed)
        except ValueError as exc:                   # name collect's own argument
            raise type(exc)(str(exc).replace("`sigma`", "`noise`")) from None
    X = Xtraj[:, :, :-1].reshape(n, K * T)
    Y = Xtraj[:, :, 1:].reshape(n, K * T)
    return Snapshots(X, Y, Us.reshape(m, K * T), dt=dt, n_traj=K, n_steps=T)
