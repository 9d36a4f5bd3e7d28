"""Checks for unit 05 (open-loop MPC, thesis 3.5): the reference window the
receding-horizon loop hands to the controller, the open-loop loop itself, and the belief
C z_k the open-loop controller plans from.

The learner's results are compared with the master's on the same inputs (stored by
``koopedu release``, :mod:`._expected`); a loop's record is also replayed step by step
with the controller's own plans, to say which mistake a wrong run shows. The loop and
belief checks use :func:`koopedu.course.checks.unit06.loop_problem`: a damped pendulum
(2 states) controlled by a linear MPC whose predictor is the plant's local linearization
at rest, so the controller's own prediction really drifts from the plant and open loop
differs from full feedback.
"""

from __future__ import annotations

import numpy as np

from ._core import CheckReport, run_check
from ._expected import Answer
from .unit06 import as_run, loop_problem, loop_record, unchanged

__all__ = ["preview_window", "open_loop_run", "belief_rollout"]

#: The window is a copy of columns of y_ref: exact, up to the stored values' ~9 digits.
TOL = 1e-10
#: Two runs of the same QPs from the same state agree to the solver's precision; 1e-7
#: leaves room for the active-set solver's round-off over 50 steps of a stable loop.
LOOP_TOL = 1e-7

_WINDOW = Answer("unit05.preview_window")
_OPEN = Answer("unit05.open_loop_run")
_BELIEF = Answer("unit05.belief_rollout")


def preview_window(fn, *, verbose: bool = True, seed: int = 0, n_outputs: int = 2,
                     horizon: int = 10) -> CheckReport:
    """Check ``fn(y_ref, k, horizon) -> window`` (p, Np+1): columns k ... k+Np of
    y_ref (p, T), the last column held past the end.

    Cases (seeded random references, T = 40, Np = ``horizon``): shape; inside the
    reference; straddling its end; entirely past its end; at the last column; k = 0;
    Np = 0 (one column) and Np = 1; a reference of one column; ``n_outputs`` outputs at the
    end; y_ref unchanged after the calls.
    """
    rng = np.random.default_rng(seed)

    def body(case):
        T, Np = 40, int(horizon)
        y_ref = rng.normal(size=(1, T))
        y_before = y_ref.copy()
        w = np.asarray(fn(y_ref, 5, Np))
        case("shape (p, Np+1)", w.shape == (1, Np + 1), f"found {w.shape}, want {(1, Np + 1)}",
             "r_k ... r_{k+Np} are Np+1 columns: the cost (3.5) has a term for each", stop=True)
        p = int(n_outputs)
        y_p = rng.normal(size=(p, 12))
        for name, y, k, n, hint in [
            ("inside the reference (k = 5)", y_ref, 5, Np, "columns k, k+1, ..., k+Np: the "
             "window starts at the current step k, not k+1"),
            ("straddling the end (k = T - 4)", y_ref, T - 4, Np,
             "past the last column, repeat the last column (hold the final reference); do not "
             "wrap around to the start or pad with zeros"),
            ("past the end (k = T + 3)", y_ref, T + 3, Np, "every column is the last column "
             "of y_ref"),
            ("at the last column (k = T - 1)", y_ref, T - 1, Np, "every column is the last "
             "column of y_ref"),
            ("at k = 0", y_ref, 0, Np, "the window starts at column k"),
            ("Np = 0 (one column)", y_ref, T - 2, 0, "with horizon 0 the window is column k "
             "alone, shape (p, 1)"),
            ("Np = 1 at the end", y_ref, T - 1, 1, "two columns, r_k and r_{k+1}, the last "
             "one held"),
            ("a reference of one column", y_ref[:, :1], 3, Np, "T = 1: every column is that one"),
            (f"{p} outputs (p = {p}) at the end", y_p, 7, 6, "slice columns, keep all rows"),
        ]:
            want = _WINDOW(y, k, n)
            got = np.asarray(fn(y, k, n))
            err = (float(np.max(np.abs(got.astype(float) - want)))
                   if got.shape == want.shape else np.inf)
            case(name, err <= TOL, f"shape {got.shape} (want {want.shape}), max error {err:.1e}",
                 hint)
        unchanged(case, "y_ref unchanged", {"y_ref": (y_ref, y_before)})

    return run_check("preview_window", body, verbose=verbose, blocks="unit05.preview_window")


def _replay(problem, x0, windows, X, U):
    """Replay a learner's run (X, U) step by step with a fresh controller: the largest
    difference between U and the controller's plans from (a) its own prediction (open loop,
    3.5) and (b) psi(x_k) measured at every step (full feedback), with the given windows."""
    _, ctrl, _, _, _ = problem
    errs = {"open loop": 0.0, "full feedback": 0.0}
    for mode in errs:
        ctrl.reset()
        z = ctrl.initial_state(np.array(x0, dtype=float))
        for k, applied in enumerate(U.T):
            if mode == "full feedback":
                z = ctrl.initial_state(X[:, k])
            planned = np.atleast_1d(ctrl.control_from(z, windows[k]))
            errs[mode] = max(errs[mode], float(np.max(np.abs(planned - applied))))
            z = ctrl.predict_state(z, applied)
    return errs


def open_loop_run(fn, *, verbose: bool = True, seed: int = 0, horizon: int = 8,
                  n_steps: int = 30) -> CheckReport:
    """Check ``fn(system, controller, x0, y_ref, n_steps, dt) -> (X, U)``, the thesis's
    open-loop receding-horizon loop (3.5): z_0 = psi(x_0) once, then the controller's own
    prediction z+ = A z + B u; X (n, n_steps+1), U (m, n_steps).

    Cases: shapes; equal (within 1e-7) to the master's run on the plant and controller of
    :func:`~koopedu.course.checks.unit06.loop_problem` (``horizon``, ``n_steps``) tracking a
    sine of the angle, on a run longer than the reference (the last value held), with
    Np = 1, and with two tracked outputs (angle and velocity); x0 and y_ref unchanged. The
    input bounds are active. A wrong run is replayed with the controller's own plans; the
    hint names the mistake when it is full feedback. ``seed`` moves the initial state and
    the phase of the sine (0: 0.6 rad at rest, phase 0).
    """
    rng = np.random.default_rng(seed)

    def body(case):
        x0 = np.array([0.6, 0.0]) if seed == 0 else rng.uniform([-1.0, -1.0], [1.0, 1.0])
        phase = 0.0 if seed == 0 else float(rng.uniform(0, 2 * np.pi))
        sine = 0.9 * np.sin(2 * np.pi * np.arange(40) / 16 + phase)
        first = True
        for label, Np, outputs, steps, ref in [
                (f"open loop, {n_steps} steps", horizon, (0,), n_steps, sine[None, :]),
                ("a run longer than the reference", horizon, (0,), 50, sine[None, :25]),
                ("Np = 1", 1, (0,), n_steps, sine[None, :]),
                ("two tracked outputs (angle and velocity)", horizon, (0, 1), n_steps,
                 np.vstack([sine, np.zeros(40)]))]:
            want = _OPEN.value(label, lambda loop, N=Np, o=outputs, s=steps, r=ref: loop_record(
                loop, N, o, x0, r, s), Np, outputs, x0, ref, steps)
            windows = _WINDOW.value("the windows of a run", lambda window, r=ref, N=Np, s=steps:
                                    np.stack([np.asarray(window(r, k, N), dtype=float)
                                              for k in range(s)]), ref, Np, steps)
            problem = loop_problem(Np, outputs)
            plant, ctrl, _, _, dt = problem
            x_in, r_in = x0.copy(), ref.copy()
            ctrl.reset()
            out = fn(plant, ctrl, x_in, r_in, steps, dt)
            if first:
                unchanged(case, "x0 and y_ref unchanged", {"x0": (x_in, x0), "y_ref": (r_in, ref)})
            run = as_run(case, out, 2, 1, steps, label if not first else "")
            first = False
            if run is None:
                continue
            X, U = run
            err = max(float(np.max(np.abs(X - want[0]))), float(np.max(np.abs(U - want[1]))))
            hint = ("z = controller.initial_state(x0) once, before the loop; at every step "
                    "plan with controller.control_from(z, window) from the window "
                    "r_k ... r_{k+Np} (your preview_window(y_ref, k, controller.horizon)), "
                    "apply u to the plant with system.step(x, u, dt), then "
                    "z = controller.predict_state(z, u)")
            if err > LOOP_TOL:
                replay = _replay(problem, x0, windows, X, U)
                if replay["full feedback"] < LOOP_TOL:
                    hint = ("your run is the full-feedback loop (Algorithm 1): you re-lifted "
                            "z = psi(x_k) from the plant at every step; in open loop the plant "
                            "is measured only at k = 0")
                elif replay["open loop"] < LOOP_TOL:
                    hint = ("each u_k is the controller's plan, but X is not the plant's run: "
                            "x_{k+1} = system.step(x_k, u_k, dt), X[:, 0] = x0")
            case(label, err <= LOOP_TOL, f"max difference from the expected run {err:.1e} "
                 f"(tolerance {LOOP_TOL:g})", hint)

    return run_check("open_loop_run", body, verbose=verbose, blocks="unit05.open_loop_run")


def belief_rollout(fn, *, verbose: bool = True, seed: int = 0, n_steps: int = 25
                   ) -> CheckReport:
    """Check ``fn(controller, x0, U) -> Y`` (p, T): the outputs the open-loop controller
    believes, y_k = C z_k with z_0 = psi(x_0), z_{k+1} = A z_k + B u_k (its
    ``initial_state``, ``predict_state`` and ``output_of``).

    Cases: shape (p, T); the first column is C psi(x_0); equal to the master's belief within
    1e-10 on seeded random initial states and inputs (T = ``n_steps``), on the inputs of the
    master's open-loop run, with two tracked outputs (p = 2) and for one step (T = 1);
    x0 and U unchanged after the calls.
    """
    rng = np.random.default_rng(seed)

    def believed(outputs, x0, U, label):
        return _BELIEF.value(label, lambda bel: np.asarray(
            bel(loop_problem(8, outputs)[1], np.array(x0, dtype=float), np.array(U, dtype=float)),
            dtype=float), outputs, x0, U)

    def body(case):
        _, ctrl, _, _, _ = loop_problem()
        x0 = rng.uniform([-1.5, -1.0], [1.5, 1.0])
        U = rng.uniform(-1.5, 1.5, size=(1, n_steps))      # some beyond the bounds |u| <= 1
        want = believed((0,), x0, U, "random inputs")
        x_in, U_in = x0.copy(), U.copy()
        Y = np.asarray(fn(ctrl, x_in, U_in), dtype=float)
        case("shape (p, T)", Y.shape == want.shape, f"found {Y.shape}, want {want.shape}",
             "one column per step, one row per tracked output: y = controller.output_of(z), "
             "not the lifted state z itself", stop=True)
        unchanged(case, "x0 and U unchanged", {"x0": (x_in, x0), "U": (U_in, U)})
        e0 = float(np.max(np.abs(Y[:, 0] - want[:, 0])))
        case("column 0 is C psi(x_0)", e0 <= TOL, f"max error {e0:.1e}",
             "the belief at step 0 is the lifted initial state: "
             "controller.output_of(controller.initial_state(x0)), before any input")
        err = float(np.max(np.abs(Y - want)))
        hint = ("after recording y_k = C z_k, propagate with the input of that step: "
                "z = controller.predict_state(z, U[:, k])")
        if Y.shape[1] > 1 and np.max(np.abs(Y[:, :-1] - want[:, 1:])) < 1e-9:
            hint = "your belief is one step ahead: record y_k before applying u_k"
        case("random inputs", err <= TOL, f"max error {err:.1e}", hint)

        x_run = np.array([1.8, 0.0])
        _, U_run = _OPEN.value("inputs of a run for the belief", lambda loop: loop_record(
            loop, 8, (0,), x_run, loop_problem()[3], n_steps), x_run, n_steps)
        for label, outputs, x, u in [
                ("the inputs of an open-loop run", (0,), x_run, U_run),
                ("two tracked outputs (p = 2)", (0, 1), x0, U),
                ("one step (T = 1)", (0,), x0, U[:, :1])]:
            want = believed(outputs, x, u, label)
            _, c, _, _, _ = loop_problem(8, outputs)
            Y = np.asarray(fn(c, x.copy(), u.copy()), dtype=float)
            err = float(np.max(np.abs(Y - want))) if Y.shape == want.shape else np.inf
            case(label, err <= TOL, f"shape {Y.shape} (want {want.shape}), max error {err:.1e}",
                 "stack the (p,) outputs as columns, np.array(Y).T (a reshape mixes the rows "
                 "when p > 1)" if len(outputs) > 1 else hint)

    return run_check("belief_rollout", body, verbose=verbose, blocks="unit05.belief_rollout")
