"""A system with a finite Koopman-invariant subspace (Brunton et al. 2016).

Discrete form, autonomous (``n_inputs = 0``):

    x1+ = lam x1
    x2+ = mu x2 + (lam^2 - mu) x1^2

psi = [x1, x2, x1^2] spans an invariant subspace: psi+ = A psi with

    A = [[lam, 0,  0        ],
         [0,   mu, lam^2-mu ],
         [0,   0,  lam^2    ]]

so EDMD with that dictionary is exact (to rounding). The continuous twin
x1' = lam x1, x2' = mu (x2 - x1^2) has the invariant subspace [x1, x2, x1^2] as well.
"""

from __future__ import annotations

import numpy as np

from .._validation import as_array, check_positive
from . import ops
from .base import ControlSystem

__all__ = ["SlowManifold"]


class SlowManifold(ControlSystem):
    """The slow-manifold system with an exact three-dimensional Koopman lift.

    Parameters
    ----------
    lam, mu : float
        Eigenvalues. Discrete form: multipliers (|lam|, |mu| < 1 for a stable map).
        Continuous form: rates (negative for a stable flow).
    continuous : bool
        ``False`` (default): the map above; :meth:`step` applies it exactly and ignores
        ``dt``. ``True``: the flow x1' = lam x1, x2' = mu (x2 - x1^2), integrated by RK4.

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> sm = ke.SlowManifold(lam=0.9, mu=0.5)
    >>> X = sm.simulate([1.0, 1.0], np.zeros((0, 3)), dt=1.0)
    >>> X[:, 1]
    array([0.9 , 0.81])
    """

    def __init__(self, lam: float = 0.9, mu: float = 0.5, *, continuous: bool = False):
        self.lam = float(lam)
        self.mu = float(mu)
        self.continuous = bool(continuous)
        if not (np.isfinite(self.lam) and np.isfinite(self.mu)):
            raise ValueError("`lam` and `mu` must be finite")
        super().__init__(self._flow, n_states=2, n_inputs=0, state_names=("x1", "x2"),
                         name="SlowManifold")

    def _flow(self, x, u):
        return ops.vstack([self.lam * x[0], self.mu * (x[1] - x[0] ** 2)])

    def _map(self, x):
        return np.stack([self.lam * x[0], self.mu * x[1] + (self.lam**2 - self.mu) * x[0] ** 2])

    def koopman_matrix(self) -> np.ndarray:
        """The exact 3x3 matrix with psi+ = A psi for psi = [x1, x2, x1^2] (discrete form)."""
        lam, mu = self.lam, self.mu
        return np.array([[lam, 0.0, 0.0], [0.0, mu, lam**2 - mu], [0.0, 0.0, lam**2]])

    def step(self, x, u, dt: float = 1.0) -> np.ndarray:
        if self.continuous:
            return super().step(x, u, dt)
        x = as_array(x, "x", ndim=(1, 2))
        return self._map(x)

    def casadi_step(self, dt: float = 1.0):
        """The map x+ = F(x) as a CasADi Function (discrete form), else the RK4 step."""
        if self.continuous:
            return super().casadi_step(dt)
        import casadi as ca

        x = ca.SX.sym("x", 2)
        u = ca.SX.sym("u", 0)
        xn = ca.vertcat(self.lam * x[0], self.mu * x[1] + (self.lam**2 - self.mu) * x[0] ** 2)
        return ca.Function("F", [x, u], [xn], ["x", "u"], ["x_next"])

    def simulate(self, x0, U, dt: float = 1.0) -> np.ndarray:
        if self.continuous:
            return super().simulate(x0, U, dt)
        check_positive(dt, "dt")
        x0 = as_array(x0, "x0", ndim=(1, 2))
        U = as_array(U, "U", ndim=(2, 3))
        if x0.shape[0] != 2:
            raise ValueError(f"`x0` must have 2 rows, found shape {x0.shape}")
        T = U.shape[-1]
        X = np.empty(x0.shape + (T + 1,))
        X[..., 0] = x0
        for k in range(T):
            X[..., k + 1] = self._map(X[..., k])
        return X
