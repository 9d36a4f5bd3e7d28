"""Delay embeddings: the block Hankel matrix (Arbabi and Mezic 2017, Hankel DMD) and a
delay-coordinate data set for EDMD with inputs.

A system observed through an output y_k (p,) that is too small to be a state becomes one
in delay coordinates: the column [y_j; y_{j+1}; ...; y_{j+d-1}] of the Hankel matrix
(Takens' embedding). For a linear system of order n with an observable output, d >= n
delays make DMD on consecutive Hankel columns recover the system's n eigenvalues (Arbabi
and Mezic 2017; Brunton and Kutz 2019, sec. 7.5).

With inputs, the state of the delay system is the last outputs and inputs (Korda and
Mezic 2018, section 6, Eq. (30)): with ``delays`` = n_d past samples,

    zeta_k = [y_k; y_{k-1}; ...; y_{k-n_d}; u_{k-1}; ...; u_{k-n_d}]        ("outputs_first")
    zeta_k = [y_k; u_{k-1}; y_{k-1}; ...; u_{k-n_d}; y_{k-n_d}]              ("interleaved")

(the second is the order of the authors' code). Which one a state uses is one
:class:`DelayEmbedding`: :func:`delay_snapshots` builds the fit's data with it and
:meth:`DelayEmbedding.state` builds the controller's state online with the same row map,
so the two cannot disagree. The authors' DC motor (section 8.2) has n_d = 1:
``DelayEmbedding(1, 1, delays=1)`` has the 3 entries (y_k, y_{k-1}, u_{k-1}).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._arguments import ShapeError, as_array, check_choice, check_int, warn
from .data import Snapshots

__all__ = ["hankel", "delay_snapshots", "DelayEmbedding", "DelayState", "DELAY_ORDERS"]

#: The orders of a delay state (see the module docstring).
DELAY_ORDERS = ("outputs_first", "interleaved")


@dataclass(frozen=True)
class DelayEmbedding:
    """The layout of a delay state of p outputs and m inputs with ``delays`` = n_d past
    samples (Korda and Mezic 2018, Eq. (30)): the one row map that the fit
    (:func:`delay_snapshots`) and the controller (:class:`DelayState`) share.

    Parameters
    ----------
    n_outputs : int
        p >= 1, the measured outputs.
    n_inputs : int
        m >= 0.
    delays : int
        n_d >= 0, the number of past samples: the paper's n_d (n_d = 1 is
        (y_k, y_{k-1}, u_{k-1}); n_d = 0 is y_k alone). It is ``n_delays - 1`` of
        :func:`hankel` and the old positional ``n_delays`` of :func:`delay_snapshots`,
        which count output samples.
    order : {"outputs_first", "interleaved"}
        koopedu's order (default) or the authors' (see the module docstring).

    Attributes
    ----------
    n_states : int
        (n_d + 1) p + n_d m, the size of the delay state.
    names : tuple of str
        The entry of each row, e.g. ``("y[k]", "y[k-1]", "u[k-1]")``.

    Examples
    --------
    >>> import koopedu as ke
    >>> ke.DelayEmbedding(1, 1, delays=1).names
    ('y[k]', 'y[k-1]', 'u[k-1]')
    >>> ke.DelayEmbedding(1, 1, delays=1, order="interleaved").names
    ('y[k]', 'u[k-1]', 'y[k-1]')
    """

    n_outputs: int
    n_inputs: int
    delays: int
    order: str = "outputs_first"

    def __post_init__(self):
        put = object.__setattr__
        put(self, "n_outputs", check_int(self.n_outputs, "n_outputs", minimum=1))
        put(self, "n_inputs", check_int(self.n_inputs, "n_inputs", minimum=0))
        put(self, "delays", check_int(self.delays, "delays", minimum=0))
        put(self, "order", check_choice(self.order, "order", DELAY_ORDERS))

    @property
    def n_states(self) -> int:
        return (self.delays + 1) * self.n_outputs + self.delays * self.n_inputs

    def blocks(self) -> list[tuple[str, int]]:
        """The blocks of the state in order: ("y", i) is y_{k-i} (p rows), ("u", i) is
        u_{k-i} (m rows)."""
        d = self.delays
        if self.order == "outputs_first":
            return [("y", i) for i in range(d + 1)] + [("u", i) for i in range(1, d + 1)]
        out = [("y", 0)]
        for i in range(1, d + 1):
            out += [("u", i), ("y", i)]
        return out

    @property
    def names(self) -> tuple[str, ...]:
        def lag(i):
            return "k" if i == 0 else f"k-{i}"

        names = []
        for kind, i in self.blocks():
            size = self.n_outputs if kind == "y" else self.n_inputs
            base = f"{kind}[{lag(i)}]"
            names += [base] if size == 1 else [f"{kind}{j + 1}[{lag(i)}]" for j in range(size)]
        return tuple(names)

    def stack(self, Ys, Us) -> np.ndarray:
        """The delay states of whole trajectories, shape (n_states, n_traj, T - n_d + 1).

        Ys (p, n_traj, T + 1) outputs, Us (m, n_traj, T) inputs; column j of the result is
        zeta_{j + n_d}, the first step with a full history (y_k for k = n_d ... T)."""
        d = self.delays
        T1 = Ys.shape[2]
        ks = np.arange(d, T1)
        parts = [(Ys[:, :, ks - i] if kind == "y" else Us[:, :, ks - i])
                 for kind, i in self.blocks()]
        return np.concatenate(parts, axis=0)

    def state_from(self, y_hist, u_hist) -> np.ndarray:
        """One delay state (n_states,) from the newest-first histories y_hist
        [y_k, ..., y_{k-n_d}] (n_d + 1 arrays (p,)) and u_hist [u_{k-1}, ..., u_{k-n_d}]."""
        parts = [(y_hist[i] if kind == "y" else u_hist[i - 1]) for kind, i in self.blocks()]
        return np.concatenate(parts) if parts else np.zeros(0)

    def check_model(self, model, name: str = "controller") -> None:
        """Refuse a predictor whose lift does not take this delay state: a wrong size
        (the count of delays), or a fit on delay states of another layout (recorded by
        :func:`koopedu.edmd` in ``model.info["delay"]``). The ValueError names ``name``,
        ``delays`` or ``order`` and both layouts."""
        lift = getattr(model, "lift", None)
        n = getattr(lift, "n_states", None)
        if n is not None and int(n) != self.n_states:
            raise ValueError(
                f"the delay state has {self.n_states} entries {self.names} (delays = "
                f"{self.delays}, p = {self.n_outputs}, m = {self.n_inputs}), but the "
                f"`{name}`'s lift takes {n}: the count of `delays` differs from the fit's "
                f"(the paper's n_d counts past samples: n_d = 1 is (y_k, y_{{k-1}}, u_{{k-1}}))")
        fitted = (getattr(model, "info", None) or {}).get("delay")
        if isinstance(fitted, DelayEmbedding) and fitted != self:
            what = "order" if fitted.order != self.order else "delays"
            raise ValueError(
                f"the `{name}`'s model was fitted on delay states {fitted.names} "
                f"(order={fitted.order!r}, delays={fitted.delays}) but the controller "
                f"builds {self.names} (order={self.order!r}, delays={self.delays}): the "
                f"`{what}` differs; build both with the same DelayEmbedding")


class DelayState:
    """The delay state built online, step by step, in the layout of a
    :class:`DelayEmbedding` (so it equals the columns of :func:`delay_snapshots`).

    ``start(y0)`` begins a run at the measured output y_0; ``push(u, y)`` records that
    input u_{k-1} was applied and y_k measured; :attr:`ready` says whether n_d steps have
    been taken (the history is full) and :meth:`state` returns zeta_k. Until then a
    controller cannot plan: Korda and Mezic's code starts its loop by applying u = 0 for
    n_d steps (one zero-input step for n_d = 1), which is what
    :class:`koopedu.mpc.OutputFeedbackMPC` does.

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> s = ke.DelayState(ke.DelayEmbedding(1, 1, delays=1))
    >>> s.start([0.5]); s.ready
    False
    >>> s.push([0.0], [0.7]); s.ready, s.state().tolist()
    (True, [0.7, 0.5, 0.0])
    """

    def __init__(self, embedding: DelayEmbedding):
        if not isinstance(embedding, DelayEmbedding):
            raise TypeError(f"`embedding` must be a DelayEmbedding, got "
                            f"{type(embedding).__name__}")
        self.embedding = embedding
        self._y: list[np.ndarray] = []
        self._u: list[np.ndarray] = []

    def _vector(self, v, size: int, name: str) -> np.ndarray:
        v = np.array(v, dtype=float).reshape(-1)         # a copy: the history owns it
        if v.shape != (size,):
            raise ShapeError(f"`{name}` must have shape ({size},), found {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError(f"`{name}` contains NaN or infinite entries")
        return v

    def start(self, y0) -> None:
        """Begin at the measured output y_0 (p,); the input history is empty."""
        self._y = [self._vector(y0, self.embedding.n_outputs, "y0")]
        self._u = []

    def push(self, u, y) -> None:
        """Record the input u_{k-1} (m,) applied over the last step and the output y_k (p,)
        measured now."""
        if not self._y:
            raise ValueError("call `start(y0)` before `push`")
        d = self.embedding.delays
        self._u.insert(0, self._vector(u, self.embedding.n_inputs, "u"))
        self._y.insert(0, self._vector(y, self.embedding.n_outputs, "y"))
        del self._u[d:], self._y[d + 1:]

    @property
    def ready(self) -> bool:
        """Whether the history holds n_d past steps (a delay state exists)."""
        return bool(self._y) and len(self._y) == self.embedding.delays + 1

    def state(self) -> np.ndarray:
        """zeta_k, shape (n_states,), in the embedding's order."""
        if not self.ready:
            raise ValueError(f"the delay state needs {self.embedding.delays} past step(s); "
                             f"{max(len(self._y) - 1, 0)} taken so far")
        return self.embedding.state_from(self._y, self._u)


def hankel(Y, n_delays: int) -> np.ndarray:
    """The block Hankel matrix of a measured sequence.

    Parameters
    ----------
    Y : array, shape (p, T) or (T,), real or complex
        Outputs y_0 ... y_{T-1} as columns (a 1-d array is one output, p = 1). Fewer
        columns than rows (T < p) warns: the data are likely transposed.
    n_delays : int
        d >= 1, the number of consecutive samples stacked in a column.

    Returns
    -------
    H : array, shape (p * d, T - d + 1), of Y's dtype (float or complex)
        Column j is [y_j; y_{j+1}; ...; y_{j+d-1}] (rows i p .. (i+1) p - 1 hold y_{j+i}).

    Examples
    --------
    >>> import koopedu as ke
    >>> ke.hankel([0.0, 1.0, 2.0, 3.0], 2)
    array([[0., 1., 2.],
           [1., 2., 3.]])
    """
    Y = as_array(Y, "Y", ndim=(1, 2), dtype=complex if np.iscomplexobj(Y) else float)
    if Y.ndim == 1:
        Y = Y[None, :]
    p, T = Y.shape
    if T < p:
        warn(f"`Y` has shape {Y.shape}: fewer samples (columns, T = {T}) than "
             f"outputs (rows, p = {p}); samples must be columns, so pass Y.T if "
             "the data are one sample per row")
    d = check_int(n_delays, "n_delays", minimum=1)
    if d > T:
        raise ValueError(f"`n_delays` = {d} exceeds the number of samples T = {T}")
    cols = T - d + 1
    return np.vstack([Y[:, i:i + cols] for i in range(d)])


def delay_snapshots(Ys, Us, n_delays: int | None = None, dt: float | None = None, *,
                    delays: int | None = None, order: str = "outputs_first") -> Snapshots:
    """Snapshots on delay coordinates, for EDMD with inputs and for ``KoopmanMPC``.

    The state of the delay system at step k is the stack of the current output, the
    n_d = ``delays`` past outputs and the n_d past inputs, in the layout of
    :class:`DelayEmbedding` (Korda and Mezic 2018, Eq. (30)); by default (newest first)

        x_k = [y_k; y_{k-1}; ...; y_{k-n_d}; u_{k-1}; ...; u_{k-n_d}]   ((n_d+1) p + n_d m,)

    so that x_{k+1} is a function of x_k and u_k when n_d + 1 output samples determine
    the system's state. Any koopedu :class:`~koopedu.Lift` on this state (an
    ``IdentityLift`` gives DMD with control on delays) is then fitted by
    :func:`koopedu.edmd`, and the predictor's first p outputs are the current y. Online,
    :class:`DelayState` builds the same state from the measured outputs and applied
    inputs.

    Parameters
    ----------
    Ys : array, shape (p, n_traj, T + 1)
        Measured outputs per trajectory.
    Us : array, shape (m, n_traj, T)
        Inputs per trajectory (m may be 0).
    n_delays : int, optional
        The older count: d >= 1 output samples per state (d = n_d + 1; d = 1 gives the
        outputs themselves), as in :func:`hankel`. Give this or ``delays``, not both.
    dt : float, optional
        Sampling time, s.
    delays : int, optional
        n_d >= 0, the number of past samples, as the paper counts them (n_d = 1:
        (y_k, y_{k-1}, u_{k-1})).
    order : {"outputs_first", "interleaved"}
        The layout (see :class:`DelayEmbedding`); "interleaved" is the authors' code.

    Returns
    -------
    Snapshots
        n_traj trajectories of T - n_d steps each, on states of dimension
        (n_d + 1) p + n_d m; ``delay`` holds the :class:`DelayEmbedding`.

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> Ys = np.arange(4.0).reshape(1, 1, 4); Us = 10 + np.arange(3.0).reshape(1, 1, 3)
    >>> ke.delay_snapshots(Ys, Us, delays=1).X          # columns (y_k, y_{k-1}, u_{k-1})
    array([[ 1.,  2.],
           [ 0.,  1.],
           [10., 11.]])
    """
    Ys = as_array(Ys, "Ys", ndim=3)
    Us = as_array(Us, "Us", ndim=3)
    p, n_traj, T1 = Ys.shape
    m = Us.shape[0]
    if Us.shape[1:] != (n_traj, T1 - 1):
        raise ShapeError(f"`Us` must have shape (m, {n_traj}, {T1 - 1}), found {Us.shape}")
    if (n_delays is None) == (delays is None):
        raise ValueError("give one of `delays` (n_d, the past samples: the paper's count) "
                         "and `n_delays` (n_d + 1 output samples)" +
                         (", not both" if delays is not None else ""))
    if delays is None:
        delays = check_int(n_delays, "n_delays", minimum=1) - 1
        name, shown = "n_delays", delays + 1
    else:
        delays = check_int(delays, "delays", minimum=0)
        name, shown = "delays", delays
    if delays > T1 - 2:
        raise ValueError(f"`{name}` = {shown} needs more than {T1 - 1} steps per trajectory")
    emb = DelayEmbedding(p, m, delays, order)
    S = emb.stack(Ys, Us)                                      # (n_z, n_traj, T1 - n_d)
    n = S.shape[0]
    n_steps = S.shape[2] - 1
    X = S[:, :, :-1].reshape(n, -1)
    Y = S[:, :, 1:].reshape(n, -1)
    U = Us[:, :, delays:].reshape(m, n_traj * n_steps)
    return Snapshots(X, Y, U, dt=dt, n_traj=n_traj, n_steps=n_steps, delay=emb)
