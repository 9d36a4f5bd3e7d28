"""The tracking problem (3.5) that every MPC in koopedu solves, validated once.

A :class:`TrackingProblem` holds the weights, the input box, the output bounds and the
soft-constraint settings, and its docstring is where their keywords are documented. The
dense, sparse and nonlinear controllers take ``problem=None, **problem_keywords``: a
ready-made problem, or its keywords (``Q``, ``R``, ``u_min`` ...), which they forward
to :meth:`TrackingProblem.from_keywords`; they keep read-only views of its fields under
the same names (``mpc.Q``, ``mpc.u_min``, ...).

Soft output bounds have one slack per prediction step and bounded output (s_{i,j} >= 0,
i = 1..Np), penalized by

    sum_{i=1}^{Np} sum_j  soft_weight * s_{i,j}^2 + soft_linear * s_{i,j}

so an unavoidable violation at some steps costs only at those steps and leaves the
bound in force everywhere else. The l1 term makes the penalty exact (Kerrigan and
Maciejowski, 2000, "Soft constraints and exact penalty functions in model predictive
control", UKACC International Conference on Control): whenever
the hard problem is feasible, the soft one returns its solution if ``soft_linear``
exceeds every Lagrange multiplier lambda_{i,j} of the bounds. With a slack per step
that threshold is the largest single multiplier, not their sum over the horizon, so it
does not grow with Np; it grows with the cost: scaling Q and R by c scales every
multiplier, and so the l1 weight needed, by c (and a bound in other units rescales it
by the inverse units).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from .._arguments import (
    ShapeError,
    as_array,
    check_bounds,
    check_int,
    check_nonnegative,
    check_positive,
    check_psd,
    frozen,
)

__all__ = ["TrackingProblem", "PROBLEM_KEYWORDS", "bound_vector", "weight_matrix", "row_indices"]


def weight_matrix(W, size: int, name: str) -> np.ndarray:
    """A weight as a (size, size) PSD matrix: a scalar (times I), a diagonal (size,), or a matrix."""
    W = as_array(W, name, ndim=(0, 1, 2))
    if W.ndim == 0:
        W = float(W) * np.eye(size)
    elif W.ndim == 1:
        if W.shape != (size,):
            raise ShapeError(f"`{name}` must be a scalar, shape ({size},) or ({size}, {size}), "
                             f"found {W.shape}")
        W = np.diag(W)
    elif W.shape != (size, size):
        raise ShapeError(f"`{name}` must be a scalar, shape ({size},) or ({size}, {size}), "
                         f"found {W.shape}")
    check_psd(W, name)
    return 0.5 * (W + W.T)


def bound_vector(b, size: int, name: str, default: float) -> np.ndarray:
    """A bound as a (size,) vector: None -> ``default``, scalars broadcast.

    ``default`` is -inf for a lower bound and +inf for an upper one. NaN is rejected, and
    so is an infinite entry of the wrong sign (a lower bound of +inf or an upper bound of
    -inf admits no value at all): the message names the argument.
    """
    if b is None:
        return np.full(size, default)
    b = as_array(b, name, ndim=(0, 1), finite=False)
    if np.any(np.isnan(b)):
        raise ValueError(f"`{name}` contains NaN")
    b = np.full(size, float(b)) if b.ndim == 0 else b.copy()
    if b.shape != (size,):
        raise ShapeError(f"`{name}` must be a scalar or have shape ({size},), found {b.shape}")
    wrong = np.isinf(b) & (np.sign(b) != np.sign(default))
    if np.any(wrong):
        i = int(np.argmax(wrong))
        side = "lower" if default < 0 else "upper"
        raise ValueError(f"`{name}` is a {side} bound and cannot be {b[i]:+g} (entry {i}): "
                         f"no value satisfies it; use None or {default:+g} for no bound")
    return b


def row_indices(rows, n_rows: int, name: str) -> tuple[int, ...]:
    """Validate a selection of rows (int or sequence of ints) of a matrix with n_rows rows."""
    if rows is None:
        return tuple(range(n_rows))
    idx = [rows] if np.isscalar(rows) else list(rows)
    if len(idx) == 0:
        raise ValueError(f"`{name}` must select at least one row")
    out = []
    for i in idx:
        if isinstance(i, bool) or not float(i).is_integer() or not 0 <= int(i) < n_rows:
            raise ValueError(f"`{name}` entries must be integers in [0, {n_rows}), got {i!r}")
        out.append(int(i))
    if len(set(out)) != len(out):
        raise ValueError(f"`{name}` has repeated rows: {out}")
    return tuple(out)


@dataclass(frozen=True, eq=False)
class TrackingProblem:
    """The tracking cost (3.5), the bounds and the soft-constraint settings of an MPC.

    The one place the tracking-problem keywords are documented: ``KoopmanMPC``,
    ``SparseMPC`` and ``NonlinearMPC`` take them as ``**problem_keywords`` and forward
    them here (:meth:`from_keywords`), with ``n_rows`` and ``n_inputs`` from their model.
    Every field is normalized and validated in ``__post_init__`` (a ``ValueError`` naming
    the argument), then frozen (arrays read-only).

    Parameters
    ----------
    n_rows : int
        Number of rows the outputs are chosen from: rows of C (Koopman MPC) or of the
        state x (nonlinear MPC).
    n_inputs : int
        m, the number of inputs.
    Q : float, array (p,) or (p, p)
        PSD stage weight on the output error y_i - r_i (outputs' units^-2); a scalar
        means Q I, a vector a diagonal.
    R : float, array (m,) or (m, m)
        PSD stage weight on u_i (inputs' units^-2), likewise.
    QN : float or array (p,) or (p, p), optional
        Terminal weight on y_Np - r_Np (default Q).
    u_min, u_max : float or array (m,), optional
        Hard input bounds, the inputs' units (None: unbounded). +inf as a lower or -inf
        as an upper bound is rejected. Input bounds are always hard.
    y_min, y_max : float or array (n_con,), optional
        Bounds on the rows ``constrained`` at steps i = 1..Np (None: unbounded), the
        outputs' units. The thesis bounds the lifted state by +-0.8 (3.4); with a lift
        that includes the state (C = [I 0]) bounding rows of C bounds the first lifted
        coordinates.
    output : int or sequence of int, optional
        Tracked rows (default all n_rows): y = C[output] z for Koopman MPC, x[output]
        for nonlinear MPC.
    constrained : int or sequence of int, optional
        Bounded rows (default ``output``; only with y_min or y_max).
    soft : bool
        Output bounds soft (default True): one slack s_{i,j} >= 0 per step i = 1..Np and
        bounded row j (y_{i,j} - s_{i,j} <= y_max_j, y_{i,j} + s_{i,j} >= y_min_j),
        penalized by ``sum(soft_weight * s**2 + soft_linear * s)``, so a disturbed state
        never makes the problem infeasible and a violation at some steps leaves the bound
        in force at the others. ``soft=False`` makes them hard: a state from which the
        model cannot keep the bound is then an infeasible QP (status ``"infeasible"``:
        an :class:`~koopedu.MPCFailure`, or the shifted previous plan with
        ``on_failure="fallback"``). Soft is the default because a controller in a loop
        must always return an input (the thesis's choice); it hides infeasibility, and
        Korda and Mezic's (2018, section 8.2) result that the re-linearized linear MPC
        becomes infeasible on their DC motor needs the hard bounds they use:
        ``soft=False`` (``run.status`` then records each infeasible step).
    soft_weight, soft_linear : float
        The l2 weight (> 0, default 1e5) and the l1 weight (>= 0, default 1e4) of the
        slack penalty. The l1 term makes the penalty exact: whenever the hard problem is
        feasible the soft one returns its solution, provided ``soft_linear`` exceeds
        every multiplier of the bound rows (per step, so it does not grow with Np; it
        scales with Q and R, see the module notes): raise it if a feasible bound is
        slightly violated with large Q.

    Attributes
    ----------
    n_outputs, n_con : int
        p, the tracked outputs; the bounded outputs.
    has_output_bounds : bool
    n_slack_per_step : int
        n_con if the bounds are soft, else 0 (the QP has ``n_slack_per_step * Np`` slacks).

    Examples
    --------
    >>> prob = TrackingProblem(n_rows=2, n_inputs=1, Q=10.0, R=0.1, u_min=-1, u_max=1,
    ...                        y_max=0.3, output=[0])
    >>> prob.Q.tolist(), prob.u_max.tolist(), prob.constrained, prob.n_slack_per_step
    ([[10.0]], [1.0], (0,), 1)
    """

    n_rows: int
    n_inputs: int
    Q: np.ndarray
    R: np.ndarray
    QN: np.ndarray | None = None
    u_min: np.ndarray | None = None
    u_max: np.ndarray | None = None
    y_min: np.ndarray | None = None
    y_max: np.ndarray | None = None
    output: tuple[int, ...] | None = None
    constrained: tuple[int, ...] | None = None
    soft: bool = True
    soft_weight: float = 1e5
    soft_linear: float = 1e4

    def __post_init__(self):
        put = object.__setattr__            # the dataclass is frozen once this returns
        n_rows = check_int(self.n_rows, "n_rows", minimum=1)
        m = check_int(self.n_inputs, "n_inputs", minimum=1)
        put(self, "n_rows", n_rows)
        put(self, "n_inputs", m)
        output = row_indices(self.output, n_rows, "output")
        put(self, "output", output)
        p = len(output)
        put(self, "Q", frozen(weight_matrix(self.Q, p, "Q"), "Q"))
        put(self, "R", frozen(weight_matrix(self.R, m, "R"), "R"))
        put(self, "QN", self.Q if self.QN is None else frozen(weight_matrix(self.QN, p, "QN"), "QN"))
        u_min = bound_vector(self.u_min, m, "u_min", -np.inf)
        u_max = bound_vector(self.u_max, m, "u_max", np.inf)
        check_bounds(u_min, u_max, "u_min", "u_max")
        put(self, "u_min", frozen(u_min, "u_min", finite=False))
        put(self, "u_max", frozen(u_max, "u_max", finite=False))
        bounded = self.y_min is not None or self.y_max is not None
        if bounded:
            constrained = row_indices(output if self.constrained is None else self.constrained,
                                      n_rows, "constrained")
        elif self.constrained not in (None, ()):
            raise ValueError("`constrained` given without `y_min` or `y_max`")
        else:
            constrained = ()
        put(self, "constrained", constrained)
        y_min = bound_vector(self.y_min, len(constrained), "y_min", -np.inf)
        y_max = bound_vector(self.y_max, len(constrained), "y_max", np.inf)
        check_bounds(y_min, y_max, "y_min", "y_max")
        put(self, "y_min", frozen(y_min, "y_min", finite=False))
        put(self, "y_max", frozen(y_max, "y_max", finite=False))
        put(self, "soft", bool(self.soft))
        put(self, "soft_weight", check_positive(self.soft_weight, "soft_weight"))
        put(self, "soft_linear", check_nonnegative(self.soft_linear, "soft_linear"))

    @property
    def n_outputs(self) -> int:
        """p, the number of tracked rows (rows of the reference)."""
        return len(self.output)

    @property
    def n_con(self) -> int:
        return len(self.constrained)

    @functools.cached_property
    def has_output_bounds(self) -> bool:
        return self.n_con > 0 and bool(np.any(np.isfinite(self.y_min))
                                       or np.any(np.isfinite(self.y_max)))

    @functools.cached_property
    def n_slack_per_step(self) -> int:
        return self.n_con if (self.soft and self.has_output_bounds) else 0

    @classmethod
    def from_keywords(cls, problem, keywords: dict, *, n_rows: int,
                      n_inputs: int) -> TrackingProblem:
        """The tracking problem of a controller built with ``problem=None, **keywords``.

        Either ``problem`` (a ready :class:`TrackingProblem`, checked against the sizes
        the model fixes) or the keywords of this class, ``Q`` and ``R`` required;
        ``n_rows`` and ``n_inputs`` come from the model. A keyword passed as None counts
        as not given (its default).

        Raises
        ------
        TypeError
            An unknown keyword (named, with the valid ones listed), or ``Q`` or ``R``
            missing.
        ValueError
            Both ``problem`` and keywords, a ``problem`` that is not a TrackingProblem or
            whose sizes are not the model's, or a bad value (from the constructor).

        Examples
        --------
        >>> prob = TrackingProblem.from_keywords(None, {"Q": 1.0, "R": 0.1, "output": [0]},
        ...                                      n_rows=2, n_inputs=1)
        >>> prob.n_outputs, TrackingProblem.from_keywords(prob, {}, n_rows=2, n_inputs=1) is prob
        (1, True)
        """
        unknown = sorted(set(keywords) - set(PROBLEM_KEYWORDS))
        if unknown:
            sized = " (n_rows and n_inputs are the model's)" if (
                {"n_rows", "n_inputs"} & set(unknown)) else ""
            if "Np" in unknown:
                sized += " (the horizon is the keyword `horizon`)"
            raise TypeError(f"unexpected keyword argument(s) {unknown}{sized}; the "
                            f"tracking-problem keywords are {', '.join(PROBLEM_KEYWORDS)} "
                            f"(see help(ke.mpc.TrackingProblem))")
        given = {k: v for k, v in keywords.items() if v is not None}
        if problem is not None:
            if not isinstance(problem, TrackingProblem):
                raise ValueError(f"`problem` must be a TrackingProblem, got "
                                 f"{type(problem).__name__}")
            if given:
                raise ValueError(f"pass either `problem` or the keywords {sorted(given)}, "
                                 f"not both")
            for name, size in (("n_rows", n_rows), ("n_inputs", n_inputs)):
                if getattr(problem, name) != size:
                    raise ValueError(f"`problem` has {name} = {getattr(problem, name)}, the "
                                     f"model has {size}")
            return problem
        missing = [name for name in ("Q", "R") if name not in given]
        if missing:
            raise TypeError(f"missing the tracking-problem keyword(s) {missing} (or pass a "
                            f"ready `problem`)")
        return cls(n_rows=n_rows, n_inputs=n_inputs, **given)


#: The keywords of :class:`TrackingProblem` a controller forwards (all its fields but the
#: sizes, which the model fixes).
PROBLEM_KEYWORDS = tuple(f.name for f in dataclasses.fields(TrackingProblem)
                         if f.name not in ("n_rows", "n_inputs"))


class ProblemView:
    """Read-only views of ``self.problem`` under the names the notebooks use
    (``Q``, ``R``, ``QN``, ``u_min``, ``u_max``, ``y_min``, ``y_max``, ``output``, ...)."""

    problem: TrackingProblem

    Q = property(lambda self: self.problem.Q, doc="Stage weight (p, p) on y_i - r_i.")
    R = property(lambda self: self.problem.R, doc="Stage weight (m, m) on u_i.")
    QN = property(lambda self: self.problem.QN, doc="Terminal weight (p, p).")
    u_min = property(lambda self: self.problem.u_min, doc="Input lower bounds (m,).")
    u_max = property(lambda self: self.problem.u_max, doc="Input upper bounds (m,).")
    y_min = property(lambda self: self.problem.y_min, doc="Output lower bounds (n_con,).")
    y_max = property(lambda self: self.problem.y_max, doc="Output upper bounds (n_con,).")
    output = property(lambda self: list(self.problem.output), doc="Tracked rows.")
    constrained = property(lambda self: list(self.problem.constrained), doc="Bounded rows.")
    soft = property(lambda self: self.problem.soft, doc="Soft output bounds?")
    soft_weight = property(lambda self: self.problem.soft_weight, doc="l2 slack weight.")
    soft_linear = property(lambda self: self.problem.soft_linear, doc="l1 slack weight.")
    n_con = property(lambda self: self.problem.n_con, doc="Number of bounded outputs.")
    has_output_bounds = property(lambda self: self.problem.has_output_bounds)

    @property
    def n_outputs(self) -> int:
        """p, the number of tracked outputs (rows of the reference)."""
        return self.problem.n_outputs

    @property
    def n_slack(self) -> int:
        """Slack variables of the MPC problem: one per step (i = 1..Np) and soft bound."""
        return self.problem.n_slack_per_step * self.horizon
