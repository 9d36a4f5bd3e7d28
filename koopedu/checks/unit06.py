"""Checks for unit 06 (closed-loop MPC): the receding-horizon loop with the thesis's
re-initialization rule (Algorithm 1, 3.5-3.6), and the controller's belief error.

The loop check uses a small nonlinear plant (a damped pendulum, 2 states) controlled by a
Koopman MPC whose predictor is the plant's local linearization at rest, so the
controller's own prediction drifts from the plant and the three modes give different
runs; the learner's loop must reproduce :func:`koopedu.closed_loop` in each.
"""

from __future__ import annotations

import numpy as np

from ..edmd import local_linearization
from ..loop import closed_loop
from ..metrics import rmse
from ..mpc import KoopmanMPC
from ..systems import ControlSystem, ops
from ._core import CheckReport, run_check

__all__ = ["receding_horizon_loop", "belief_gap", "loop_problem"]

TOL = 1e-7


def _pendulum(x, u):
    return ops.vstack([x[1], -4.0 * ops.sin(x[0]) - 0.4 * x[1] + 2.0 * u[0]])


def loop_problem(horizon: int = 8):
    """(plant, controller, x0, y_ref, dt) of the loop check: a damped pendulum from 1.8 rad,
    a linear-predictor MPC (local linearization at rest) tracking a step of its angle."""
    dt = 0.05
    plant = ControlSystem(_pendulum, n_states=2, n_inputs=1, name="DampedPendulum")
    model = local_linearization(plant, np.zeros(2), np.zeros(1), dt)
    ctrl = KoopmanMPC(model, horizon=horizon, Q=10.0, R=0.05, u_min=-1.0, u_max=1.0,
                      output=[0])
    y_ref = np.where(np.arange(40) < 20, 0.5, -0.3)[None, :]
    return plant, ctrl, np.array([1.8, 0.0]), y_ref, dt


def receding_horizon_loop(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(system, controller, x0, y_ref, n_steps, dt, reinit_every) -> (X, U)``
    against :func:`koopedu.closed_loop` (X (n, n_steps+1), U (m, n_steps)).

    Cases: shapes; full feedback (``reinit_every=1``); never re-initialized (``None``, the
    thesis's open loop 3.5); every 7 steps (the 3.6 rule at another period); each within
    1e-7 of koopedu's run.
    """
    del seed  # deterministic problem

    def body(case):
        plant, ctrl, x0, y_ref, dt = loop_problem()
        n_steps = 30
        ctrl.reset()
        out = fn(plant, ctrl, x0.copy(), y_ref.copy(), n_steps, dt, 1)
        ok = isinstance(out, (tuple, list)) and len(out) == 2
        case("returns (X, U)", ok, f"got {type(out).__name__}", "return the states and inputs",
             stop=True)
        X, U = (np.asarray(v, dtype=float) for v in out)
        case("shapes", X.shape == (2, n_steps + 1) and U.shape == (1, n_steps),
             f"X {X.shape} (want {(2, n_steps + 1)}), U {U.shape} (want {(1, n_steps)})",
             "X holds x_0 ... x_{n_steps} as columns; U the applied u_0 of each step",
             stop=True)
        hints = {
            1: "Algorithm 1: z = controller.initial_state(x_k) at every step",
            None: "open loop (3.5): initial_state(x_0) once, then z = "
                  "controller.predict_state(z, u) after every step; never measure again",
            7: "re-initialize when k % reinit_every == 0 (k = 0, 7, 14, ...), and predict with "
               "the controller's model in between",
        }
        for mode, label in [(1, "full feedback (reinit_every=1)"),
                            (None, "never re-initialized (reinit_every=None, 3.5)"),
                            (7, "re-initialized every 7 steps (the 3.6 rule)")]:
            ctrl.reset()
            ref_run = closed_loop(plant, ctrl, x0, y_ref, n_steps, dt, reinit_every=mode,
                                  progress=False)
            ctrl.reset()
            X, U = (np.asarray(v, dtype=float) for v in
                    fn(plant, ctrl, x0.copy(), y_ref.copy(), n_steps, dt, mode))
            if X.shape != ref_run.x.shape or U.shape != ref_run.u.shape:
                case(label, False, f"shapes X {X.shape}, U {U.shape}", hints[mode])
                continue
            err = max(float(np.max(np.abs(X - ref_run.x))), float(np.max(np.abs(U - ref_run.u))))
            case(label, err <= TOL, f"max difference from koopedu.closed_loop {err:.1e} "
                 f"(tolerance {TOL:g})", hints[mode] + "; the reference window is "
                 "ke.loop.reference_window(y_ref, k, controller.horizon)")

    return run_check("receding_horizon_loop", body, verbose=verbose)


def belief_gap(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(run) -> float``: the RMSE (3.1) between what the controller believes the
    tracked outputs are (``run.y_model``, C z) and what the plant's outputs are (``run.y``).

    Cases: equals ``koopedu.rmse(run.y_model, run.y)`` within 1e-10 (relative) on the
    open-loop and re-initialized runs of the loop check's problem; zero under full feedback
    with an exact lift (the identity).
    """
    del seed

    def body(case):
        plant, ctrl, x0, y_ref, dt = loop_problem()
        for mode, label in [(None, "open-loop run"), (7, "re-initialized run")]:
            ctrl.reset()
            run = closed_loop(plant, ctrl, x0, y_ref, 30, dt, reinit_every=mode, progress=False)
            got = float(fn(run))
            want = rmse(run.y_model, run.y)
            case(label, abs(got - want) <= 1e-10 * max(1.0, want),
                 f"yours {got:.6g}, expected {want:.6g}",
                 "sqrt of the mean over time of (run.y_model - run.y)^2; run.y = run.x[run.output]")
        ctrl.reset()
        run = closed_loop(plant, ctrl, x0, y_ref, 30, dt, reinit_every=1, progress=False)
        got = float(fn(run))
        case("full feedback, exact lift: no gap", abs(got) <= 1e-12, f"got {got:.2g}",
             "with z = psi(x_k) at every step the belief C z is the measured output")

    return run_check("belief_gap", body, verbose=verbose)
