"""The receding-horizon loop (thesis Algorithm 1) and the thesis's two other modes (3.5-3.6).

Algorithm 1 (Koopman MPC, closed-loop operation): at every step k, measure x_k on the
real system, set z_0 = psi(x_k), solve the MPC problem, apply only u_0, repeat. The plant
here is always the true nonlinear system: RK4 over one sampling step
(:meth:`ControlSystem.step`), or, for a plant with events (the landers of unit 07), its
own ``advance(x, u, dt)``, which finds the events inside the step; the loop then stops at
the events it is asked to (``stop_on``) and records the shorter last interval.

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

**The controller.** Any object that follows :class:`koopedu.Controller` (reset,
control, last, horizon, n_outputs and the plant sizes) runs with full feedback; the
open-loop modes need a :class:`koopedu.mpc.PredictiveController` (initial_state,
control_from, predict_state, output_of). :mod:`koopedu.mpc.protocol` documents both.
The loop reads ``controller.horizon`` (Np) at every step, so a horizon may shrink.

**Output feedback** (Korda and Mezic 2018, sections 6 and 8.2). With ``measure`` (the
plant's measured rows, y = x[rows], or a callable y = h(x)), the loop hands the
controller y_k instead of x_k: a :class:`koopedu.mpc.OutputFeedbackMPC` builds its delay
state zeta_k from the past outputs and the inputs it applied (in the layout of the fit's
:class:`koopedu.DelayEmbedding`), taking u = 0 while the history is short, as the
authors' code does. The plant is still simulated in its own state; only full feedback
(``reinit_every=1``) is meaningful here.

**The reference the controller sees** (``preview``): ``"window"`` (default) slides the
preview r_k ... r_{k+Np} (Algorithm 1 of the thesis: the MPC knows the reference ahead);
``"hold"`` gives the next sample r_{k+1} held over the whole horizon, what Korda and
Mezic's published code does (their controller does not know the reference ahead, so a
step is seen only when it happens).

What the loop checks before and during a run is :mod:`koopedu._loop_arguments`; what it
records, and the :class:`Run` made of that, is :mod:`koopedu._loop_record`.
"""

from __future__ import annotations

import contextlib
import time

import numpy as np

from ._arguments import check_choice, check_int, check_positive
from ._loop_arguments import (
    PREVIEWS,
    check_loop_controller,
    check_plant,
    check_sizes,
    checked_input,
    initial_state,
    measurement,
    reference_array,
    stop_events,
)
from ._loop_record import Trace, belief_of
from .run import Run

__all__ = ["Run", "closed_loop", "preview_window"]


def preview_window(y_ref: np.ndarray, k: int, horizon: int, preview: str = "window"
                     ) -> np.ndarray:
    """The reference the controller gets at step k, from the reference (p, T) with its
    last column held past the end.

    ``preview="window"``: columns k ... k+Np, the preview r_k ... r_{k+Np} (thesis
    Algorithm 1). ``preview="hold"``: the next sample r_{k+1} repeated Np+1 times (Korda
    and Mezic's code).

    Returns
    -------
    array, shape (p, Np+1)

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> r = np.array([[0.0, 1.0, 2.0, 3.0]])
    >>> ke.loop.preview_window(r, 1, 3), ke.loop.preview_window(r, 1, 3, "hold")
    (array([[1., 2., 3., 3.]]), array([[2., 2., 2., 2.]]))
    """
    T = y_ref.shape[1]
    if preview == "hold":
        idx = np.full(horizon + 1, min(k + 1, T - 1))
    else:
        idx = np.minimum(np.arange(k, k + horizon + 1), T - 1)
    return y_ref[:, idx]


def closed_loop(system, controller, x0, y_ref, n_steps: int, dt: float, *, reinit_every=1,
                stop_on=None, measure=None, preview: str = "window", progress: bool = True,
                label: str = "") -> Run:
    """Simulate the receding-horizon loop, Algorithm 1, with the true system as the plant.

    At step k: if k is a re-initialization step, set the controller's state from the plant
    (z = psi(x_k) for Koopman MPC); solve from the controller's state with the reference
    window r_k ... r_{k+Np}; apply u_0 to the plant (RK4 over dt, or the plant's
    ``advance`` for a plant with events); propagate the controller's state with its own
    model (z+ = A z + B u_0).

    Parameters
    ----------
    system : ControlSystem
        The plant (e.g. ``CartPendulum()``, ``VerticalLander()``). If it has an
        ``advance(x, u, dt) -> (x_next, time_flown, u_applied, event)`` method (the
        landers), the loop steps it with that, records the input it applied and stops
        at the events named in ``stop_on``.
    controller : Controller
        Any :class:`koopedu.Controller` (KoopmanMPC, SparseMPC, NonlinearMPC, the
        offset-free and landing controllers, a learner's own class); the open-loop modes
        need a :class:`koopedu.mpc.PredictiveController`. Its ``n_states``,
        ``n_inputs`` and ``dt`` must be the plant's and the loop's.
    x0 : array, shape (n,)
        Initial plant state.
    y_ref : array, shape (p, T), any T >= 1 (or (T,) for p = 1), or None
        Reference for the controller's tracked outputs. The loop hands the controller
        Np+1 columns at each step (see ``preview``) and holds the last column past the
        end. None for a controller that tracks no reference (``n_outputs`` 0, e.g. a
        landing controller with a fixed target): then ``control(x, None)`` is called.
    n_steps : int
        Largest number of control steps (the run lasts at most n_steps dt seconds).
    dt : float
        Sampling time, s (must match ``controller.dt`` unless that is None).
    reinit_every : int or None
        1: full feedback (Algorithm 1). None or 0: never re-initialized after k = 0, the
        thesis's open-loop mode (3.5). 100 at dt = 0.01: every 1 s, the thesis's
        "closed-loop" mode (3.6). See the module docstring.
    measure : sequence of int or callable, optional
        Output feedback: the controller gets y_k = x_k[measure] (the plant's measured
        rows, e.g. ``DCMotor.output_rows``) or y_k = measure(x_k) instead of x_k, and its
        ``n_states`` must be the size of y (an :class:`koopedu.mpc.OutputFeedbackMPC`).
        Needs ``reinit_every=1``. With rows, the run's ``output`` is the plant rows of the
        tracked outputs, so ``run.rmse()`` works; with a callable the run records the
        measurements in ``run.info["y"]`` (q, T+1) and the reference in
        ``run.info["y_ref"]``, and has no state rows to track.
    preview : {"window", "hold"}
        ``"window"`` (default): the sliding preview r_k ... r_{k+Np} (the thesis's
        Algorithm 1). ``"hold"``: the next sample r_{k+1} held over the horizon (Korda
        and Mezic's published code). See the module docstring.
    stop_on : str or sequence of str, optional
        Plant events that end the run (default: all of the plant's ``events``; for the
        landers ``("touchdown", "empty_tank")``; a touchdown always ends it). Only for
        plants with events.
    progress : bool
        Show a progress bar (tqdm.auto) if the run takes longer than about 2 s.
    label : str
        Name of the run (legends, summaries).

    Returns
    -------
    Run
        ``event`` is ``"completed"`` (n_steps on a plant without events), ``"timeout"``
        (n_steps on an event plant without a stopping event) or the event that stopped it.

    Raises
    ------
    TypeError
        A controller that does not follow the protocol the mode needs (the missing
        members are named).
    ValueError
        State size, input count or dt of the plant and the controller that disagree
        (named), a bad reference or argument.
    MPCFailure
        If a solve fails and the controller was built with ``on_failure="raise"``.

    Notes
    -----
    The controller is reset first (``reset(x0)``), so no warm start or fallback plan is
    carried over from a previous run and a run is reproducible.
    ``NonlinearMPC(method="slsqp")`` needs seconds per step at Np = 100: run it for a few
    steps only.

    Examples
    --------
    A cart x'' = -2 x' + u (an integrator in position), its exact linear model (RK4 of a
    linear ODE is linear), and a step of the position to 0.5 m:

    >>> import numpy as np, koopedu as ke
    >>> from koopedu.systems import ops
    >>> cart = ke.ControlSystem(lambda x, u: ops.vstack([x[1], -2.0 * x[1] + u[0]]),
    ...                         n_states=2, n_inputs=1)
    >>> A = cart.step(np.eye(2), np.zeros((1, 2)), 0.05)
    >>> B = cart.step(np.zeros((2, 1)), np.ones((1, 1)), 0.05)
    >>> model = ke.KoopmanPredictor(A, B, np.eye(2), ke.IdentityLift(2), dt=0.05)
    >>> mpc = ke.KoopmanMPC(model, horizon=20, Q=10.0, R=0.1, u_min=-1, u_max=1, output=[0])
    >>> run = ke.closed_loop(cart, mpc, [0.0, 0.0], [[0.5]], 200, 0.05, progress=False)
    >>> run.n_steps, run.event, bool(run.ok.all()), bool(abs(run.x[0, -1] - 0.5) < 1e-3)
    (200, 'completed', True, True)
    """
    n_steps = check_int(n_steps, "n_steps", minimum=1)
    dt = check_positive(dt, "dt")
    reinit = 0 if reinit_every is None else check_int(reinit_every, "reinit_every", minimum=0)
    preview = check_choice(preview, "preview", PREVIEWS)
    if measure is not None and reinit != 1:
        raise ValueError(f"`measure` (output feedback) needs reinit_every=1, got "
                         f"reinit_every={reinit_every!r}: the controller's state is built "
                         f"from the measurements")
    check_plant(system)
    check_loop_controller(controller, reinit)
    x0 = initial_state(system, x0)
    h, rows = None, None
    if measure is not None:
        h, rows = measurement(system, measure, x0)
    check_sizes(system, controller, dt, None if h is None else h(x0).size)
    stop = stop_events(system, stop_on)
    p = int(controller.n_outputs)
    ref = reference_array(y_ref, p)

    # no warm start or plan from a previous run
    controller.reset(x0.copy() if h is None else h(x0))
    if ref is not None and controller.horizon is None:
        raise ValueError(f"`controller` ({type(controller).__name__}) has horizon None, "
                         f"but a horizon is needed to slide the window of `y_ref`")
    trace = Trace(x0, p)
    bar = contextlib.nullcontext()
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=n_steps, delay=2.0, desc=label or type(controller).__name__,
                   leave=False)
    with bar:
        s, event = _fly(system, controller, trace, ref, n_steps, dt, reinit, stop,
                        bar if progress else None, h, preview)
    T = len(trace.u)
    if not p:
        final = None
    elif h is not None:                          # no plant state to believe in
        final = np.full(p, np.nan)
    elif reinit == 1:                            # what it would believe at x_T
        final = belief_of(controller, trace.x[-1], p)
    else:                                        # its own prediction one period on
        final = controller.output_of(s)
    y_rec = np.zeros((0, T + 1)) if ref is None else preview_window(ref, 0, T)
    output = None
    if h is not None:
        tracked = list(getattr(controller, "output", range(p)))
        output = [rows[j] for j in tracked] if rows is not None else []
    run = trace.run(controller=controller, system=system, final_belief=final,
                    y_ref=y_rec if output != [] else np.zeros((0, T + 1)),
                    reinit=reinit, event=event, dt=dt, label=label, output=output)
    if h is not None:
        run.info["y"] = np.array([h(x) for x in trace.x], float).T
        run.info["y_ref"] = y_rec
        run.info["measure"] = rows if rows is not None else measure
    run.info["preview"] = preview
    return run


def _fly(system, controller, trace: Trace, ref, n_steps: int, dt: float, reinit: int,
         stop: tuple, bar, h=None, preview: str = "window"):
    """Algorithm 1 (and the modes 3.5-3.6) for at most n_steps periods, recorded in
    ``trace``; returns the controller's last internal state (None with full feedback)
    and how the run ended (``"completed"``, ``"timeout"`` or the stopping event)."""
    event_plant = hasattr(system, "advance")
    x, s = trace.x0.copy(), None
    for k in range(n_steps):
        window = (None if ref is None else
                  preview_window(ref, k, int(controller.horizon), preview))
        t0 = time.perf_counter()
        if reinit == 1:                                      # lines 2-5: measure, solve
            u = controller.control(x if h is None else h(x), window)
        else:
            if s is None or (reinit > 0 and k % reinit == 0):
                s = controller.initial_state(x)              # lines 2-3, only sometimes
            trace.belief.append(np.asarray(controller.output_of(s), float))
            u = controller.control_from(s, window)           # lines 4-5
        elapsed = time.perf_counter() - t0
        plan = trace.solved(controller, elapsed, k)
        u = checked_input(u, system.n_inputs, k)
        if reinit == 1 and trace.p:                          # the plan starts at C z_k
            trace.belief.append(plan[:, 0] if plan.shape[1] else
                                np.full(trace.p, np.nan) if h is not None else
                                belief_of(controller, x, trace.p))
        if event_plant:                                      # line 6: the real system
            x, tau, u_plant, ev = system.advance(x, u, dt)
        else:
            x, tau, u_plant, ev = system.step(x, u, dt), dt, u, None
        trace.flown(x, u_plant, trace.t[-1] + tau if event_plant else (k + 1) * dt)
        if reinit != 1:                                      # its own prediction (3.5-3.6)
            s = controller.predict_state(s, u)
        if bar is not None:
            bar.update(1)
        if ev is not None:
            trace.events.append((k, float(trace.t[-1]), ev))
            if ev in stop:
                return s, ev
    return s, "timeout" if event_plant else "completed"
