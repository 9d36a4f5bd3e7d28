"""`ControlSystem`: a continuous-time model dx/dt = f(x, u), its RK4 discretization,
its Jacobians and its CasADi form, all from one right-hand side.

The thesis writes the plant as x+ = f(x, u) (2.1) and obtains it from a continuous model
(2.52) by numerical integration (3.3 uses ode45). koopedu uses the classical fourth-order
Runge-Kutta scheme with a fixed step ``dt`` (the sampling time), the same integrator
Korda and Mezic use, with the correct last stage ``k4 = f(x + dt k3, u)``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .._validation import ShapeError, as_array, check_int, check_positive

__all__ = ["ControlSystem", "rk4_step"]


def rk4_step(f: Callable, x, u, dt: float):
    """One classical Runge-Kutta step of dx/dt = f(x, u) with u held constant (zero-order hold).

    Works on numpy arrays (columns are independent states) and on CasADi symbols.

    Parameters
    ----------
    f : callable
        ``f(x, u) -> dx/dt``.
    x : array, shape (n,) or (n, K)
    u : array, shape (m,) or (m, K)
    dt : float
        Step in seconds.
    """
    k1 = f(x, u)
    k2 = f(x + 0.5 * dt * k1, u)
    k3 = f(x + 0.5 * dt * k2, u)
    k4 = f(x + dt * k3, u)  # k4 uses k3; Korda and Mezic's code has k1 here, a bug.
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


class ControlSystem:
    """A continuous-time control system dx/dt = f(x, u).

    Parameters
    ----------
    f : callable
        Right-hand side ``f(x, u) -> dx/dt``. ``x`` has shape ``(n_states, K)`` and ``u``
        shape ``(n_inputs, K)``; the result has shape ``(n_states, K)``. Write it with the
        functions of :mod:`koopedu.systems.ops` (``ops.sin``, ``ops.vstack``, ...) and the
        same function also gives the CasADi form used by nonlinear MPC and by
        :meth:`linearize`. A plain-numpy ``f`` works for simulation; its Jacobians are then
        taken by central differences and :meth:`casadi_f` raises.
    n_states, n_inputs : int
        Dimensions n and m.
    state_names, input_names : sequence of str, optional
        Labels used in plots.
    name : str, optional

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> from koopedu.systems import ops
    >>> osc = ke.ControlSystem(lambda x, u: ops.vstack([x[1], -x[0] + u[0]]), n_states=2, n_inputs=1)
    >>> X = osc.simulate([1.0, 0.0], np.zeros((1, 100)), dt=0.01)
    >>> X.shape
    (2, 101)
    >>> bool(abs(X[0, -1] - np.cos(1.0)) < 1e-9)
    True
    """

    def __init__(self, f: Callable, n_states: int, n_inputs: int, *,
                 state_names: Sequence[str] | None = None,
                 input_names: Sequence[str] | None = None,
                 name: str | None = None):
        if not callable(f):
            raise ValueError(f"`f` must be callable f(x, u), got {type(f).__name__}")
        self._f = f
        self.n_states = check_int(n_states, "n_states", minimum=1)
        self.n_inputs = check_int(n_inputs, "n_inputs", minimum=0)
        self.state_names = tuple(state_names) if state_names is not None else tuple(
            f"x{i + 1}" for i in range(self.n_states))
        self.input_names = tuple(input_names) if input_names is not None else tuple(
            f"u{i + 1}" for i in range(self.n_inputs))
        if len(self.state_names) != self.n_states:
            raise ValueError(f"`state_names` must have {self.n_states} entries, "
                             f"found {len(self.state_names)}")
        if len(self.input_names) != self.n_inputs:
            raise ValueError(f"`input_names` must have {self.n_inputs} entries, "
                             f"found {len(self.input_names)}")
        self.name = name or type(self).__name__
        self._casadi_cache: dict = {}

    def __repr__(self) -> str:
        return f"{self.name}(n_states={self.n_states}, n_inputs={self.n_inputs})"

    # ------------------------------------------------------------------ evaluation
    def _check_xu(self, x, u, *, name_x="x", name_u="u"):
        x = as_array(x, name_x, ndim=(1, 2))
        u = as_array(u, name_u, ndim=(1, 2))
        if x.shape[0] != self.n_states:
            raise ShapeError(f"`{name_x}` must have {self.n_states} rows (one per state), "
                             f"found shape {x.shape}")
        if u.shape[0] != self.n_inputs:
            raise ShapeError(f"`{name_u}` must have {self.n_inputs} rows (one per input), "
                             f"found shape {u.shape}")
        if x.ndim != u.ndim or (x.ndim == 2 and x.shape[1] != u.shape[1]):
            raise ShapeError(f"`{name_x}` {x.shape} and `{name_u}` {u.shape} must both be "
                             "1-D or both have the same number of columns")
        return x, u

    def f(self, x, u) -> np.ndarray:
        """The right-hand side dx/dt, vectorized over columns.

        Parameters
        ----------
        x : array, shape (n,) or (n, K)
        u : array, shape (m,) or (m, K)

        Returns
        -------
        array of the shape of ``x``
        """
        x, u = self._check_xu(x, u)
        return np.asarray(self._f(x, u), dtype=float).reshape(x.shape)

    def _rhs(self, x, u):
        return self._f(x, u)

    def step(self, x, u, dt: float) -> np.ndarray:
        """One RK4 step of length ``dt`` (seconds) with u held constant: x+ = F(x, u).

        Parameters
        ----------
        x : array, shape (n,) or (n, K)
        u : array, shape (m,) or (m, K)
        """
        x, u = self._check_xu(x, u)
        dt = check_positive(dt, "dt")
        return np.asarray(rk4_step(self._rhs, x, u, dt), dtype=float).reshape(x.shape)

    def simulate(self, x0, U, dt: float) -> np.ndarray:
        """Simulate from ``x0`` under the input sequence ``U`` (zero-order hold, RK4).

        Parameters
        ----------
        x0 : array, shape (n,) or (n, K)
            One initial state, or K initial states as columns.
        U : array, shape (m, T) or (m, K, T)
            Input at each step; with K initial states, one sequence per trajectory.
        dt : float
            Sampling time in seconds.

        Returns
        -------
        X : array, shape (n, T+1) or (n, K, T+1)
            The states ``x_0 ... x_T``; ``X[..., 0] == x0``.
        """
        x0 = as_array(x0, "x0", ndim=(1, 2))
        U = as_array(U, "U", ndim=(1, 2, 3))
        dt = check_positive(dt, "dt")
        if x0.shape[0] != self.n_states:
            raise ShapeError(f"`x0` must have {self.n_states} rows (one per state), found {x0.shape}")
        if U.ndim == 1 and self.n_inputs == 1:
            U = U[None, :] if x0.ndim == 1 else U[None, None, :]
        want = (self.n_inputs, None) if x0.ndim == 1 else (self.n_inputs, x0.shape[1], None)
        if U.ndim != len(want) or U.shape[0] != self.n_inputs or (
                x0.ndim == 2 and U.shape[1] != x0.shape[1]):
            shape = "(m, T)" if x0.ndim == 1 else "(m, K, T)"
            raise ShapeError(f"`U` must have shape {shape} = {tuple('T' if w is None else w for w in want)} "
                             f"for `x0` of shape {x0.shape}, found {U.shape}")
        T = U.shape[-1]
        X = np.empty(x0.shape + (T + 1,))
        X[..., 0] = x0
        x = x0
        for k in range(T):
            x = np.asarray(rk4_step(self._rhs, x, U[..., k], dt), dtype=float).reshape(x0.shape)
            X[..., k + 1] = x
        return X

    # ------------------------------------------------------------------ symbolic form
    def casadi_f(self):
        """The right-hand side as a CasADi ``Function`` ``f(x, u) -> dx/dt`` (SX).

        Built by evaluating the same ``f`` on CasADi symbols; used by nonlinear MPC and by
        :meth:`linearize`.
        """
        if "f" not in self._casadi_cache:
            import casadi as ca

            x = ca.SX.sym("x", self.n_states)
            u = ca.SX.sym("u", self.n_inputs)
            try:
                dx = self._rhs(x, u)
                dx = ca.vertcat(*[dx[i] for i in range(self.n_states)]) if not isinstance(
                    dx, ca.SX) else dx
            except Exception as exc:  # a plain-numpy f cannot take symbols
                raise TypeError(
                    f"{self.name}: f(x, u) could not be evaluated on CasADi symbols "
                    f"({type(exc).__name__}: {exc}). Write f with koopedu.systems.ops "
                    "(ops.sin, ops.cos, ops.vstack, ...) instead of numpy functions.") from exc
            if dx.shape != (self.n_states, 1):
                raise ShapeError(f"f(x, u) on symbols must give {self.n_states} rows, found {dx.shape}")
            fc = ca.Function("f", [x, u], [dx], ["x", "u"], ["dxdt"])
            # The symbolic trace must agree with the numpy f: numpy functions fed CasADi
            # symbols can silently give NaN (e.g. np.asarray(x, dtype=float)).
            xt = 0.3 + 0.1 * np.arange(self.n_states)
            ut = 0.2 + 0.1 * np.arange(self.n_inputs)
            num = np.asarray(self._rhs(xt, ut), dtype=float).ravel()
            sym = np.array(fc(xt, ut), dtype=float).ravel()
            if not np.allclose(sym, num, rtol=1e-9, atol=1e-12, equal_nan=False):
                raise TypeError(
                    f"{self.name}: f(x, u) evaluated on CasADi symbols disagrees with the numpy "
                    f"f ({sym} vs {num}). Write f with koopedu.systems.ops (ops.sin, ops.cos, "
                    "ops.vstack, ...) instead of numpy functions.")
            self._casadi_cache["f"] = fc
        return self._casadi_cache["f"]

    def casadi_step(self, dt: float):
        """The RK4 discretization x+ = F(x, u) as a CasADi ``Function`` (SX)."""
        key = ("step", float(dt))
        if key not in self._casadi_cache:
            import casadi as ca

            fc = self.casadi_f()
            x = ca.SX.sym("x", self.n_states)
            u = ca.SX.sym("u", self.n_inputs)
            xn = rk4_step(lambda a, b: fc(a, b), x, u, check_positive(dt, "dt"))
            self._casadi_cache[key] = ca.Function("F", [x, u], [xn], ["x", "u"], ["x_next"])
        return self._casadi_cache[key]

    def linearize(self, x0, u0) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time Jacobians Ac = df/dx, Bc = df/du at (x0, u0).

        Exact (CasADi automatic differentiation) when ``f`` is written with
        :mod:`koopedu.systems.ops`; central differences otherwise.

        Parameters
        ----------
        x0 : array, shape (n,)
        u0 : array, shape (m,)

        Returns
        -------
        Ac : array, shape (n, n)
        Bc : array, shape (n, m)
        """
        x0 = as_array(x0, "x0", ndim=1)
        u0 = as_array(np.atleast_1d(u0), "u0", ndim=1)
        self._check_xu(x0, u0, name_x="x0", name_u="u0")
        try:
            fc = self.casadi_f()
        except TypeError:
            return self._linearize_fd(x0, u0)
        import casadi as ca

        x = ca.SX.sym("x", self.n_states)
        u = ca.SX.sym("u", self.n_inputs)
        J = ca.Function("J", [x, u], [ca.jacobian(fc(x, u), x), ca.jacobian(fc(x, u), u)])
        Ac, Bc = J(x0, u0)
        return np.array(Ac, dtype=float).reshape(self.n_states, self.n_states), np.array(
            Bc, dtype=float).reshape(self.n_states, self.n_inputs)

    def _linearize_fd(self, x0, u0):
        h = 1e-6
        n, m = self.n_states, self.n_inputs
        Ac = np.empty((n, n))
        Bc = np.empty((n, m))
        for j in range(n):
            e = np.zeros(n)
            e[j] = h * max(1.0, abs(x0[j]))
            Ac[:, j] = (self.f(x0 + e, u0) - self.f(x0 - e, u0)) / (2 * e[j])
        for j in range(m):
            e = np.zeros(m)
            e[j] = h * max(1.0, abs(u0[j]))
            Bc[:, j] = (self.f(x0, u0 + e) - self.f(x0, u0 - e)) / (2 * e[j])
        return Ac, Bc

