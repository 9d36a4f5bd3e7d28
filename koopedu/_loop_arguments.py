"""What :func:`koopedu.closed_loop` checks before and during a run: the plant, the
controller against its protocol, their sizes, the reference and the inputs returned.

Each check raises an error that names the argument (``system``, ``controller``, ``x0``,
``y_ref``, ``stop_on``, ``dt``) and what was expected, before the first solve, so that a
mismatch is not a numpy broadcast error ten frames down the loop.
"""

from __future__ import annotations

import numpy as np

from ._arguments import ShapeError, as_array
from .mpc.protocol import Controller, PredictiveController, check_controller

__all__ = ["check_plant", "check_loop_controller", "check_sizes", "initial_state",
           "reference_array", "stop_events", "checked_input", "measurement", "PREVIEWS"]

#: How the loop hands the reference to the controller (see :func:`koopedu.closed_loop`).
PREVIEWS = ("window", "hold")


def check_plant(system) -> None:
    """``system`` has integer ``n_states`` and ``n_inputs`` and a ``step`` or ``advance``."""
    for attr in ("n_states", "n_inputs"):
        if not isinstance(getattr(system, attr, None), (int, np.integer)):
            raise ValueError(f"`system` must be a koopedu ControlSystem (a plant with n_states, "
                             f"n_inputs and step or advance); {type(system).__name__} has no "
                             f"integer `{attr}`")
    if not (callable(getattr(system, "step", None)) or callable(getattr(system, "advance", None))):
        raise ValueError(f"`system` ({type(system).__name__}) has neither `step` nor `advance`")


def check_loop_controller(controller, reinit: int) -> None:
    """The protocol the mode needs (:class:`~koopedu.mpc.protocol.Controller`, and
    :class:`~koopedu.mpc.protocol.PredictiveController` unless ``reinit == 1``), then
    integer sizes (a TypeError naming the member)."""
    check_controller(controller, Controller)
    if reinit != 1:
        check_controller(controller, PredictiveController,
                         why=f", which the open-loop mode reinit_every={reinit or None} needs")
    for attr in ("n_states", "n_inputs", "n_outputs"):
        value = getattr(controller, attr)
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise TypeError(f"`controller.{attr}` ({type(controller).__name__}) must be an "
                            f"int, got {value!r}")


def check_sizes(system, controller, dt: float, n_measured: int | None = None) -> None:
    """State size and input count of the plant against those the controller declares, and
    the loop's ``dt`` (s) against ``controller.dt`` (unless that is None). With output
    feedback (``n_measured``, the size of y = h(x)) the controller's ``n_states`` is the
    size of what it takes, y."""
    for attr in ("n_states", "n_inputs"):
        size, want = int(getattr(controller, attr)), getattr(system, attr)
        if attr == "n_states" and n_measured is not None:
            if size != n_measured:
                raise ShapeError(f"the controller ({type(controller).__name__}) takes "
                                 f"controller.n_states = {size} values, but `measure` "
                                 f"gives y = h(x) of size {n_measured}")
            continue
        if size != want:
            hint = ""
            if attr == "n_states" and hasattr(controller, "n_measurements"):
                hint = (" (an output-feedback controller: pass `measure`, the plant's "
                        "measured rows or y = h(x))")
            elif attr == "n_states" and size > want:
                hint = (" (a controller on a delay state of past outputs and inputs? wrap it "
                        "in koopedu.mpc.OutputFeedbackMPC and pass `measure`)")
            raise ShapeError(f"the controller ({type(controller).__name__}) has "
                             f"controller.{attr} = {size} but the plant `system` has "
                             f"{attr} = {want}{hint}")
    if controller.dt is not None and not np.isclose(controller.dt, dt):
        raise ValueError(f"`dt` = {dt:g} s differs from the controller's sampling time "
                         f"controller.dt = {controller.dt:g} s")


def initial_state(system, x0) -> np.ndarray:
    """x0 as a state of the plant, shape (n,) (and the plant's own check, if it has one)."""
    x0 = as_array(x0, "x0", ndim=1)
    if x0.shape != (system.n_states,):
        raise ShapeError(f"`x0` must have shape ({system.n_states},), found {x0.shape}")
    if hasattr(system, "check_state"):
        x0 = system.check_state(x0, "x0")
    return x0


def reference_array(y_ref, p: int) -> np.ndarray | None:
    """The reference as a (p, T) array (a (T,) array for p = 1), or None for p = 0."""
    if y_ref is None:
        if p:
            raise ValueError(f"`y_ref` is None, but the controller tracks {p} output(s): "
                             f"pass a reference of shape ({p}, T)")
        return None
    if p == 0:
        raise ValueError("`y_ref` was given, but the controller tracks no outputs "
                         "(n_outputs = 0): pass y_ref=None")
    ref = as_array(y_ref, "y_ref", ndim=(1, 2))
    if ref.ndim == 1:
        if p != 1:
            raise ShapeError(f"`y_ref` must have shape ({p}, T), found {ref.shape}")
        ref = ref[None, :]
    if ref.shape[0] != p or ref.shape[1] < 1:
        raise ShapeError(f"`y_ref` must have shape ({p}, T) with T >= 1, found {ref.shape}")
    return ref


def stop_events(system, stop_on) -> tuple:
    """The events of a plant with ``advance`` that end the run (default: all of them);
    ``stop_on`` must name known events and include the plant's ``terminal_events``."""
    events = tuple(getattr(system, "events", ()))
    if not hasattr(system, "advance"):
        if stop_on:
            raise ValueError(f"`stop_on` = {stop_on!r}, but the plant {type(system).__name__} "
                             f"has no events (no `advance` method)")
        return ()
    if stop_on is None:
        return events
    stop = (stop_on,) if isinstance(stop_on, str) else tuple(stop_on)
    bad = [e for e in stop if e not in events]
    if bad:
        raise ValueError(f"`stop_on` names unknown event(s) {bad}; the plant "
                         f"{type(system).__name__} has events {events}")
    missing = [e for e in getattr(system, "terminal_events", ()) if e not in stop]
    if missing:
        raise ValueError(f"`stop_on` must include {missing}: the plant "
                         f"{type(system).__name__} cannot be flown past it")
    return stop


def checked_input(u, m: int, k: int) -> np.ndarray:
    """The input the controller returned at step k, as a finite vector of shape (m,)."""
    u = np.atleast_1d(np.asarray(u, dtype=float))
    if u.shape != (m,):
        raise ShapeError(f"the controller returned an input of shape {u.shape} at step "
                         f"{k}, but the plant `system` has n_inputs = {m}")
    if not np.all(np.isfinite(u)):
        raise ValueError(f"the controller returned a non-finite input {u} at step {k}")
    return u


def measurement(system, measure, x0: np.ndarray):
    """(h, rows) for the loop's ``measure``: h(x) -> y (q,) a finite vector, and the
    plant-state rows of y (None for a callable h). ``measure`` is a sequence of state rows
    (y = x[rows], the authors' y = Cy x with a selector Cy) or a callable h(x) -> (q,)."""
    n = system.n_states
    if callable(measure):
        def h(x):
            return np.atleast_1d(np.asarray(measure(x), dtype=float)).reshape(-1)
        rows = None
    else:
        try:
            rows = [int(r) for r in np.atleast_1d(measure)]
        except (TypeError, ValueError):
            raise ValueError(f"`measure` must be a sequence of state rows or a callable "
                             f"h(x) -> y, got {measure!r}") from None
        if not rows or any(not 0 <= r < n for r in rows) or len(set(rows)) != len(rows):
            raise ValueError(f"`measure` must name distinct state rows in 0..{n - 1}, "
                             f"got {measure!r}")
        idx = np.array(rows)

        def h(x):
            return np.asarray(x, float)[idx]
    y0 = h(x0)
    if y0.ndim != 1 or y0.size == 0 or not np.all(np.isfinite(y0)):
        raise ValueError(f"`measure` must map the state x0 to a finite vector y, got {y0!r}")
    return h, rows
