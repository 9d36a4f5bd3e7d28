"""The receding-horizon loop (thesis Algorithm 1) and the thesis's two other modes (3.5-3.6).

Algorithm 1 (Koopman MPC, closed-loop operation): at every step k, measure x_k on the
real system, set z_0 = psi(x_k), solve the MPC problem, apply only u_0, repeat. The plant
here is always the true nonlinear system (RK4 over one sampling step).

The thesis also runs its controller without this feedback. What decides the mode is how
often the controller's internal state is re-initialized from the plant:

===================  ==========================================================  =========
``reinit_every``     the controller's initial state at step k                    thesis
===================  ==========================================================  =========
``1`` (default)      psi(x_k): full feedback, Algorithm 1                        2.7, [23]
``None`` or ``0``    psi(x_0) at k = 0, then its own prediction z+ = A z + B u;  3.5
                     the plant is never measured again ("open-loop control")
``100`` (dt = 0.01)  psi(x_k) every 100 steps = 1 s, its own prediction          3.6
                     in between ("closed-loop control", re-initialized every 1 s)
===================  ==========================================================  =========

The thesis calls 3.6 "closed-loop"; in control terms only ``reinit_every=1`` is full
state feedback. For nonlinear MPC the internal state is the predicted plant state, so the
same modes apply to it.

The thesis's references for the cart position are :func:`koopedu.signals.step_reference`
(-0.3 m to +0.3 m at 2.5 s, Figure 3.12) and :func:`koopedu.signals.sine_reference`
(Figure 3.14)::

    ref = ke.signals.step_reference(1000, 0.01)                  # (1, 1000), 10 s
    run = ke.closed_loop(ke.CartPendulum(), mpc, [0, 0, np.pi, 0], ref, 1000, 0.01)
    run.rmse(), run.rrmse()                                     # Tables 3.6-3.9
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ._validation import ShapeError, as_array, check_int, check_positive
from .metrics import rmse as _rmse
from .metrics import rrmse as _rrmse

__all__ = ["Run", "closed_loop", "reference_window"]


@dataclass
class Run:
    """The record of one closed-loop simulation.

    Attributes
    ----------
    t : array, shape (n_steps+1,)
        Times, s.
    x : array, shape (n, n_steps+1)
        Plant states x_0 ... x_{n_steps}.
    u : array, shape (m, n_steps)
        Applied inputs.
    y_ref : array, shape (p, n_steps+1)
        The reference at each time (held at its last value past its end).
    output : list of int
        State rows that track ``y_ref`` (the controller's ``output``).
    solve_time : array, shape (n_steps,)
        Controller time per step, s (re-initialization/lift included, plant excluded).
    status : list of str
        Solver status per step.
    ok : array of bool, shape (n_steps,)
        Whether each solve succeeded (False: the controller fell back, see its docs).
    y_model : array, shape (p, n_steps+1)
        The controller's own belief of the tracked outputs at each step (C z for Koopman
        MPC): equal to the plant's outputs (up to the lift's accuracy) under full feedback,
        drifting away in the open-loop mode (3.5).
    y_pred : array, shape (p, n_steps, Np+1)
        The predicted outputs of every plan (``y_pred[:, k]`` was made at step k).
    dt : float
    reinit_every : int or None
    label : str
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    y_ref: np.ndarray
    output: list
    solve_time: np.ndarray
    status: list
    ok: np.ndarray
    y_model: np.ndarray
    y_pred: np.ndarray
    dt: float
    reinit_every: int | None = 1
    label: str = ""
    info: dict = field(default_factory=dict)

    @property
    def y(self) -> np.ndarray:
        """The plant's tracked outputs x[output], shape (p, n_steps+1)."""
        return self.x[self.output]

    @property
    def n_steps(self) -> int:
        return self.u.shape[1]

    @property
    def n_failed(self) -> int:
        """Number of steps whose solve failed."""
        return int(np.count_nonzero(~self.ok))

    def rmse(self, *, skip: int = 0) -> float:
        """Tracking RMSE (3.1) of the outputs against the reference (all outputs, all steps).

        Parameters
        ----------
        skip : int
            Leave out the first ``skip`` samples.
        """
        return _rmse(self.y[:, skip:], self.y_ref[:, skip:])

    def rrmse(self, *, skip: int = 0) -> float:
        """Relative tracking RMSE in percent (3.2), as the thesis's Tables 3.6-3.9."""
        return _rrmse(self.y[:, skip:], self.y_ref[:, skip:])

    def median_solve_time(self) -> float:
        """Median controller time per step, s."""
        return float(np.median(self.solve_time))

    def plot(self, *, others: dict | None = None, y_bounds=None, u_bounds=None, title=None,
             ylabel=None):
        """Outputs against the reference and the inputs below; returns a matplotlib Figure.

        Parameters
        ----------
        others : dict of str to Run, optional
            More runs drawn on the same axes (e.g. ``{"nonlinear MPC": run_n}``).
        y_bounds, u_bounds : (lo, hi), optional
            Drawn as dotted lines.
        """
        from .plotting import plot_tracking

        runs = {self.label or "run": self}
        runs.update(others or {})
        kw = {} if ylabel is None else {"ylabel": ylabel}
        return plot_tracking(runs, self.y_ref[0], self.dt, output=self.output[0],
                             y_bounds=y_bounds, u_bounds=u_bounds, title=title, **kw)

    def summary(self) -> str:
        """One line: RMSE, rRMSE, median time per step, failures."""
        return (f"{self.label or 'run'}: RMSE {self.rmse():.4f}, rRMSE {self.rrmse():.2f} %, "
                f"median {1e3 * self.median_solve_time():.3f} ms/step, "
                f"{self.n_failed} failed of {self.n_steps}")

    def __repr__(self):
        return (f"Run({self.label or 'run'}, n_steps={self.n_steps}, reinit_every="
                f"{self.reinit_every}, rmse={self.rmse():.4g})")


def reference_window(y_ref: np.ndarray, k: int, horizon: int) -> np.ndarray:
    """Columns k ... k+Np of the reference (p, T), the last column held past the end.

    Returns
    -------
    array, shape (p, Np+1)
    """
    T = y_ref.shape[1]
    idx = np.minimum(np.arange(k, k + horizon + 1), T - 1)
    return y_ref[:, idx]


def _controller_parts(controller):
    for attr in ("initial_state", "control_from", "predict_state", "output_of", "horizon",
                 "n_outputs"):
        if not hasattr(controller, attr):
            raise ValueError(f"`controller` must be a koopedu MPC (KoopmanMPC, SparseMPC, "
                             f"NonlinearMPC); {type(controller).__name__} has no `{attr}`")


def closed_loop(system, controller, x0, y_ref, n_steps: int, dt: float, *, reinit_every=1,
                progress: bool = True, label: str = "") -> Run:
    """Simulate the receding-horizon loop, Algorithm 1, with the true system as the plant.

    At step k: if k is a re-initialization step, set the controller's state from the plant
    (z = psi(x_k) for Koopman MPC); solve from the controller's state with the reference
    window r_k ... r_{k+Np}; apply u_0 to the plant (RK4 over dt); propagate the
    controller's state with its own model (z+ = A z + B u_0).

    Parameters
    ----------
    system : ControlSystem
        The plant (e.g. ``CartPendulum()``).
    controller : KoopmanMPC, SparseMPC or NonlinearMPC
    x0 : array, shape (n,)
        Initial plant state.
    y_ref : array, shape (p, T), any T >= 1 (or (T,) for p = 1)
        Reference for the controller's tracked outputs. The loop slides a window of Np+1
        columns and holds the last column past the end.
    n_steps : int
        Number of control steps (the run lasts n_steps dt seconds).
    dt : float
        Sampling time, s (should match the controller's model).
    reinit_every : int or None
        1: full feedback (Algorithm 1). None or 0: never re-initialized after k = 0, the
        thesis's open-loop mode (3.5). 100 at dt = 0.01: every 1 s, the thesis's
        "closed-loop" mode (3.6). See the module docstring.
    progress : bool
        Show a progress bar (tqdm.auto) if the run takes longer than about 2 s.
    label : str
        Name of the run (legends, summaries).

    Returns
    -------
    Run

    Raises
    ------
    MPCFailure
        If a solve fails and the controller was built with ``on_failure="raise"``.

    Notes
    -----
    The controller is reset first (no warm start or fallback plan is carried over from a
    previous run), so a run is reproducible. ``NonlinearMPC(method="slsqp")`` needs seconds
    per step at Np = 100: run it for a few steps only.
    """
    _controller_parts(controller)
    n_steps = check_int(n_steps, "n_steps", minimum=1)
    dt = check_positive(dt, "dt")
    if reinit_every is None:
        reinit = 0
    else:
        reinit = check_int(reinit_every, "reinit_every", minimum=0)
    x0 = as_array(x0, "x0", ndim=1)
    if x0.shape != (system.n_states,):
        raise ShapeError(f"`x0` must have shape ({system.n_states},), found {x0.shape}")
    p, Np = controller.n_outputs, controller.horizon
    ref = as_array(y_ref, "y_ref", ndim=(1, 2))
    if ref.ndim == 1:
        if p != 1:
            raise ShapeError(f"`y_ref` must have shape ({p}, T), found {ref.shape}")
        ref = ref[None, :]
    if ref.shape[0] != p or ref.shape[1] < 1:
        raise ShapeError(f"`y_ref` must have shape ({p}, T) with T >= 1, found {ref.shape}")
    model_dt = getattr(getattr(controller, "model", None), "dt", None)
    if model_dt is None:
        model_dt = getattr(controller, "dt", None)
    if model_dt is not None and not np.isclose(model_dt, dt):
        raise ValueError(f"`dt` = {dt:g} s differs from the controller's model dt = "
                         f"{model_dt:g} s")

    if hasattr(controller, "reset"):
        controller.reset()                     # no warm start or fallback plan from a previous run
    n, m = system.n_states, system.n_inputs
    X = np.empty((n, n_steps + 1))
    Uapp = np.empty((m, n_steps))
    Y_model = np.empty((p, n_steps + 1))
    Y_pred = np.empty((p, n_steps, Np + 1))
    times = np.empty(n_steps)
    ok = np.zeros(n_steps, dtype=bool)
    status: list[str] = []
    X[:, 0] = x0
    x = x0.copy()
    state = None

    steps = range(n_steps)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=n_steps, delay=2.0, desc=label or type(controller).__name__,
                   leave=False)
    try:
        for k in steps:
            t0 = time.perf_counter()
            if state is None or (reinit > 0 and k % reinit == 0):
                state = controller.initial_state(x)          # Algorithm 1, lines 2-3
            Y_model[:, k] = controller.output_of(state)
            u = controller.control_from(state, reference_window(ref, k, Np))   # line 4-5
            times[k] = time.perf_counter() - t0
            sol = controller.last
            status.append(sol.status)
            ok[k] = sol.ok
            Y_pred[:, k] = sol.y_pred
            Uapp[:, k] = u
            x = system.step(x, u, dt)                        # line 6: the real system
            X[:, k + 1] = x
            if reinit != 1:                                  # own prediction (3.5-3.6)
                state = controller.predict_state(state, u)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    if reinit == 1:
        Y_model[:, -1] = controller.output_of(controller.initial_state(x))
    else:
        Y_model[:, -1] = controller.output_of(state)
    output = list(getattr(controller, "output", range(p)))
    t = np.arange(n_steps + 1) * dt
    return Run(t=t, x=X, u=Uapp, y_ref=reference_window(ref, 0, n_steps)[:, :n_steps + 1],
               output=output, solve_time=times, status=status, ok=ok, y_model=Y_model,
               y_pred=Y_pred, dt=dt, reinit_every=None if reinit == 0 else reinit,
               label=label, info={"controller": repr(controller)})
