"""Linear MPC re-linearized at every step: Korda and Mezic's (2018, section 8.2) L-MPC
baseline.

At step k the plant's model is linearized at the measured state and the previous input,
(x_k, u_{k-1}), and discretized (:func:`koopedu.local_linearization`: the affine model
x+ = A x + B u + c on z = [x; 1]); the dense QP of :class:`koopedu.KoopmanMPC` is then
solved for that model. The controller is built once and its model replaced in place by
:meth:`koopedu.KoopmanMPC.update_model` at every step, instead of a new ``KoopmanMPC``
per step. The authors' L-MPC has hard output bounds, which is why it becomes
infeasible when the bound is active and the local model is wrong (their scenario 2,
the cosine reference with |y| <= 0.4): pass ``soft=False`` (the default here, as in the
paper) and ``on_failure="fallback"`` to run on past such a step.
"""

from __future__ import annotations

import time

import numpy as np

from ..linearization import local_linearization
from .koopman import KoopmanMPC

__all__ = ["RelinearizedMPC"]


class RelinearizedMPC:
    """Linear MPC on the model linearized at (x_k, u_{k-1}) at every step (Korda and
    Mezic 2018, section 8.2, "L-MPC").

    Parameters
    ----------
    system : ControlSystem
        The plant's model (Jacobians by CasADi when f is written with
        :mod:`koopedu.systems.ops`).
    dt : float
        Sampling time, s.
    horizon : int
        Np.
    u_start : array, shape (m,), optional
        The "previous input" of the first step (default zeros, as the authors).
    soft : bool
        Soft output bounds; default False, the paper's hard bounds.
    **keywords
        The rest of the tracking problem and the solver options of
        :class:`koopedu.KoopmanMPC` (``Q``, ``R``, ``u_min``, ``u_max``, ``y_min``,
        ``y_max``, ``output``, ``constrained``, ``on_failure``, ``solver``, ...); the rows
        are the plant state's.

    Attributes
    ----------
    mpc : KoopmanMPC
        The dense MPC whose model is replaced at every step.
    last : MPCSolution
        The latest solve; ``lift_time`` is the time to linearize and update the model.

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> lmpc = ke.mpc.RelinearizedMPC(ke.DCMotor(), 0.01, 20, Q=1.0, R=0.01, u_min=-1,
    ...                               u_max=1, output=[1])
    >>> lmpc.reset(); u = lmpc.control(np.array([0.0, 0.1]), [0.3])
    >>> u.shape, lmpc.last.status
    ((1,), 'solved')
    """

    def __init__(self, system, dt: float, horizon: int = 100, *, u_start=None,
                 soft: bool = False, **keywords):
        self.system = system
        m = system.n_inputs
        self.u_start = np.zeros(m) if u_start is None else np.array(u_start, float).reshape(m)
        x_lin = np.zeros(system.n_states)
        model = local_linearization(system, x_lin, self.u_start, dt)
        self.mpc = KoopmanMPC(model, horizon, soft=soft, **keywords)
        self._dt = float(dt)
        self._u_prev = self.u_start.copy()
        self.last = None

    # the controller protocol (koopedu.mpc.protocol.Controller)
    n_states = property(lambda self: self.system.n_states)
    n_inputs = property(lambda self: self.system.n_inputs)
    n_outputs = property(lambda self: self.mpc.n_outputs)
    horizon = property(lambda self: self.mpc.horizon)
    dt = property(lambda self: self._dt)
    output = property(lambda self: self.mpc.output)
    problem = property(lambda self: self.mpc.problem)

    def reset(self, x0=None) -> None:
        """Forget the plan, the warm start and the previous input (back to ``u_start``)."""
        self.mpc.reset()
        self._u_prev = self.u_start.copy()
        self.last = None

    def control(self, x, y_ref) -> np.ndarray:
        """Linearize at (x, u_{k-1}), update the model, solve; u_k (m,)."""
        t0 = time.perf_counter()
        x = np.asarray(x, float)
        lin = local_linearization(self.system, x, self._u_prev, self._dt)
        self.mpc.update_model(lin.A, lin.B)
        t_model = time.perf_counter() - t0
        try:
            u = self.mpc.control(x, y_ref)
        finally:
            self.last = self.mpc.last
            if self.last is not None:
                self.last.lift_time = t_model
        self._u_prev = np.asarray(u, float).copy()
        return u

    def __repr__(self):
        return f"RelinearizedMPC({self.system!r}, horizon={self.horizon})"
