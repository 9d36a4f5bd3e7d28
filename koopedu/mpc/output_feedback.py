"""Output feedback the Korda-Mezic way: a controller whose state is built from past
outputs and inputs (Korda and Mezic 2018, sections 6 and 8.2).

When only an output y_k = h(x_k) is measured, Korda and Mezic lift a delay state
zeta_k = [y_k; y_{k-1}; ...; u_{k-1}; ...] (Eq. (30)) instead of the plant state, fit the
predictor on delay-state data (:func:`koopedu.delay_snapshots`) and, in the loop, build
zeta_k from the measurements and the inputs the controller applied. An
:class:`OutputFeedbackMPC` is that loop's controller: it wraps any controller whose
``control`` takes a delay state (a :class:`koopedu.KoopmanMPC` on a lift of zeta) and
keeps the history in a :class:`koopedu.DelayState`, in the one layout of the fit's
:class:`koopedu.DelayEmbedding` (it refuses a model fitted on another layout or count).

Start-up: until n_d steps have been taken there is no delay state; like the authors'
code, the controller then applies u = 0 (one zero-input step for n_d = 1), recorded with
status ``"start-up (u = 0)"``.

Run it with ``koopedu.closed_loop(plant, ofb, x0, ref, n_steps, dt, measure=rows)``: the
loop measures y_k = x_k[rows] (or a callable h(x_k)) and calls ``ofb.control(y_k, window)``.
"""

from __future__ import annotations

import numpy as np

from ..delay import DelayEmbedding, DelayState
from ._common import MPCSolution
from .protocol import check_controller

__all__ = ["OutputFeedbackMPC", "START_UP"]

START_UP = "start-up (u = 0)"


class OutputFeedbackMPC:
    """A delay-state controller driven by measured outputs (Korda and Mezic 2018, 8.2).

    Parameters
    ----------
    controller : Controller
        The controller on the delay state: ``controller.control(zeta, y_ref)`` with zeta of
        shape (embedding.n_states,), e.g. a :class:`koopedu.KoopmanMPC` whose lift takes the
        delay state. Its ``n_states`` must be ``embedding.n_states`` (the count of delays),
        and if its model was fitted by :func:`koopedu.edmd` on
        :func:`koopedu.delay_snapshots`, on the same layout (else a ValueError naming
        ``delays`` or ``order``).
    embedding : DelayEmbedding
        The layout of the delay state (the one the data were built with).

    Attributes
    ----------
    n_states : int
        p, the size of what :meth:`control` takes: the measured output y_k.
    n_measurements : int
        p, the same (the closed loop's ``measure`` must return p values).
    output : list of int
        The tracked outputs as indices into y_k (the controller's tracked rows, which must
        lie in the y_k block of the delay state).
    state : DelayState
        The online history.

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> emb = ke.DelayEmbedding(1, 1, delays=1)      # zeta = (y_k, y_{k-1}, u_{k-1})
    >>> A = np.array([[1.5, -0.5, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    >>> B = np.array([[0.1], [0.0], [1.0]])
    >>> model = ke.KoopmanPredictor(A, B, np.eye(3), ke.IdentityLift(3), dt=0.1)
    >>> ofb = ke.mpc.OutputFeedbackMPC(
    ...     ke.KoopmanMPC(model, horizon=10, Q=1.0, R=0.01, u_min=-1, u_max=1, output=[0]), emb)
    >>> ofb.reset([0.0]); ofb.control([0.0], [1.0]).tolist(), ofb.last.status
    ([0.0], 'start-up (u = 0)')
    >>> bool(ofb.control([0.0], [1.0])[0] > 0), ofb.last.status
    (True, 'solved')
    """

    def __init__(self, controller, embedding: DelayEmbedding):
        check_controller(controller)
        if not isinstance(embedding, DelayEmbedding):
            raise TypeError(f"`embedding` must be a koopedu DelayEmbedding, got "
                            f"{type(embedding).__name__}")
        n = int(controller.n_states)
        if n != embedding.n_states:
            raise ValueError(
                f"the `controller` takes states of size {n} (controller.n_states) but the "
                f"delay state {embedding.names} has {embedding.n_states} entries: the count "
                f"of `delays` ({embedding.delays}) differs from the fit's")
        if int(controller.n_inputs) != embedding.n_inputs:
            raise ValueError(f"the `controller` has {controller.n_inputs} inputs but the "
                             f"`embedding` {embedding.n_inputs}")
        model = getattr(controller, "model", None)
        if model is not None:
            embedding.check_model(model)
        y_rows = list(range(embedding.n_outputs))       # y_k comes first in every order
        tracked = list(getattr(controller, "output", range(int(controller.n_outputs))))
        if any(r not in y_rows for r in tracked):
            raise ValueError(f"the `controller` tracks rows {tracked} of the delay state "
                             f"{embedding.names}; only the current outputs (rows {y_rows}) "
                             f"can be compared with the reference")
        self.controller = controller
        self.embedding = embedding
        self.state = DelayState(embedding)
        self.output = [y_rows.index(r) for r in tracked]
        self.last: MPCSolution | None = None
        self._u_prev: np.ndarray | None = None

    # the controller protocol (koopedu.mpc.protocol.Controller), on measured outputs
    @property
    def n_states(self) -> int:
        return self.embedding.n_outputs

    @property
    def n_measurements(self) -> int:
        return self.embedding.n_outputs

    @property
    def n_inputs(self) -> int:
        return int(self.controller.n_inputs)

    @property
    def n_outputs(self) -> int:
        return int(self.controller.n_outputs)

    @property
    def horizon(self):
        return self.controller.horizon

    @property
    def dt(self):
        return self.controller.dt

    def reset(self, y0=None) -> None:
        """Forget the history, the warm start and the plan (the next :meth:`control`
        starts the history at its measurement)."""
        self.controller.reset(None)
        self.state = DelayState(self.embedding)
        self.last = None
        self._u_prev = None

    def control(self, y, y_ref) -> np.ndarray:
        """u_k for the measured output y_k (p,): push (u_{k-1}, y_k) into the history and
        solve from the delay state, or apply u = 0 while the history is short (start-up)."""
        if self._u_prev is None:
            self.state.start(y)
        else:
            self.state.push(self._u_prev, y)
        if self.state.ready:
            u = np.atleast_1d(np.asarray(self.controller.control(self.state.state(), y_ref),
                                         float))
            self.last = self.controller.last
        else:
            u = np.zeros(self.n_inputs)
            Np = int(self.horizon)
            self.last = MPCSolution(u=np.zeros((self.n_inputs, Np)),
                                    y_pred=np.zeros((self.n_outputs, 0)), status=START_UP,
                                    ok=True, solve_time=0.0, lift_time=0.0, qp_time=0.0)
        self._u_prev = u.copy()
        return u

    def __repr__(self):
        return f"OutputFeedbackMPC({self.controller!r}, {self.embedding!r})"
