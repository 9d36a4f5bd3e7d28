"""Koopman MPC that lands a rocket (thesis 3.7, issue 5 part 3).

The pieces, in the order the data flows (DESIGN.md):

1. **Coordinates.** The controller works in xi = [r, v, zeta] with zeta = ln m, and its
   input is the thrust *acceleration* a = T / m plus a slack sigma >= |a|:
   u = [a; sigma]. Then

       r' = v,    v' = a - q v - (0, g(h)),    zeta' = m'/m = -|a| / (Isp g0),

   with q v the drag acceleration (3.8) (q = rho(h) S_ref C_D |v| / (2 m), 1/s),

   so gravity and thrust enter linearly and the mass dynamics are *linear* in the slack:
   zeta' = -sigma / (Isp g0). The fuel used, m0 - m_f = m0 (1 - exp(zeta_f - zeta_0)),
   is monotone in zeta_f = zeta_0 - sum(sigma) dt / (Isp g0): minimizing sum(sigma) is
   minimizing fuel, a *linear* cost (Acikmese and Ploen 2007).
2. **Lift.** :class:`LanderLift` adds to xi the observables that carry the only remaining
   nonlinearity, the drag: 1 (gravity is an affine term), the drag acceleration vector
   k rho(h) |v| v / m, its magnitude-like companion k rho(h) |v|^3 / m and the density
   ratio exp(-beta h). The predictor z+ = A z + B u (2.7) is then fitted by EDMD
   (:func:`koopedu.edmd`, (2.37)) from data of the true nonlinear model under random thrust
   histories over the landing envelope (:func:`landing_data`, :func:`fit_landing_model`).
3. **Controller.** :class:`KoopmanLandingMPC` solves, every control period, the convex
   second-order cone program

       minimize    dt sum_k sigma_k + 1/2 e^T W e          (fuel + soft terminal condition)
                   + w_s dt s + (w_a dt / 2) sum_k |a_k - a_{k-1}|^2   (reserve use, smoothing)
       subject to  z_{k+1} = A z_k + B u_k + d_hat            (Koopman predictor + bias)
                   e = C z_Np - xi_target                     (terminal error)
                   |a_k| <= sigma_k                            (second-order cone)
                   T_min e^{-zeta} <= sigma_k <= (1 - r_k) T_max e^{-zeta}
                                  (linearized about the predicted zeta profile)
                   h_k >= 0

   and applies the first move T = m a_0 (receding horizon, Algorithm 1). The small
   smoothing term removes the chattering of the (nearly degenerate) fuel-optimal plans
   between lowest and full thrust. Three design rules make it land where a naive design
   crashes:

   - a **thrust reserve** r_k = ``reserve`` for every move but the first (k >= 1): a plan
     that needs full thrust at every step has no margin left for model error. The first
     move may use the reserve, s = max(0, sigma_0 - (1 - r) T_max / m), at a price w_s
     (``reserve_penalty``), so the closed loop spends it only when it is behind its plan;
   - a **shrinking horizon**: the time to go t_go = Np dt is chosen once by a 1-D search
     (the Np of least cost, with the reserve applied) and then decreases by dt each period
     (in the last ``final_window`` periods it may slip by one period, at most
     ``max_extensions`` times, when that lands more softly); a horizon that keeps its
     length lets the controller postpone the landing (hover) until the tank is dry;
   - **bias correction**: the one-step prediction error of the lifted state,
     e_k = psi(x_k) - A psi(x_{k-1}) - B u_{k-1}, is low-pass filtered into d_hat and fed to
     the prediction as a known disturbance; a small uncorrected bias near touchdown stalls
     (or speeds up) the final descent.

The prediction can be written condensed, Z = Abar z_0 + Bbar U (2.44), built with
:func:`koopedu.mpc.condense.prediction_matrices` (``form="dense"``), or with the lifted
states kept as variables and the predictor as equality constraints (``form="sparse"``,
the sparse form (2.39), the default). Both give the same optimum (a test checks it). The
altitude and mass constraints make every row of the condensed problem dense, while the
sparse form's KKT system is banded, so the sparse form pulls ahead as Np grows;
``benchmarks/landing.py`` measures both (dense / sparse time ratio per Np, in the same
process) and writes the table to ``benchmarks/results/landing.md``.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sparse

from .._random import rng_from
from .._validation import ShapeError, as_array, check_int, check_nonnegative, check_positive
from ..data import Snapshots
from ..edmd import KoopmanPredictor, edmd
from ..lifting import Lift
from ..mpc.condense import prediction_matrices
from ..systems.lander import Lander, LandingRun, PlanarLander, VerticalLander
from .reference import fuel_optimal
from .score import campaign_summary, score

__all__ = [
    "log_mass_state",
    "physical_state",
    "LanderLift",
    "landing_envelope",
    "landing_data",
    "fit_landing_model",
    "horizon_schedule",
    "fuel_from_slack",
    "KoopmanLandingMPC",
    "land",
    "CampaignResult",
    "optimum_for",
    "run_campaign",
]


# --------------------------------------------------------------------------- coordinates
def _check_lander(lander) -> Lander:
    if not isinstance(lander, (VerticalLander, PlanarLander)):
        raise ValueError(f"`lander` must be a VerticalLander or PlanarLander, got "
                         f"{type(lander).__name__}")
    return lander


def _dim(lander: Lander) -> int:
    return lander.n_dims


def log_mass_state(x) -> np.ndarray:
    """Physical lander state(s) to the controller's coordinates xi = [r, v, ln m].

    Parameters
    ----------
    x : array, shape (2d+1,) or (2d+1, K)
        ``[h, v, m]`` (vertical, d = 1) or ``[x, h, v_x, v_h, m]`` (planar, d = 2); m in kg.

    Returns
    -------
    xi : array of the same shape, the last row replaced by zeta = ln m.
    """
    x = as_array(x, "x", ndim=(1, 2))
    if x.shape[0] not in (3, 5):
        raise ShapeError(f"`x` must have 3 (vertical) or 5 (planar) rows, found {x.shape}")
    if np.any(x[-1] <= 0):
        raise ValueError("`x`: the mass (last row) must be positive")
    xi = x.copy()
    xi[-1] = np.log(x[-1])
    return xi


def physical_state(xi) -> np.ndarray:
    """Inverse of :func:`log_mass_state`: [r, v, zeta] -> [r, v, m = exp(zeta)]."""
    xi = as_array(xi, "xi", ndim=(1, 2))
    if xi.shape[0] not in (3, 5):
        raise ShapeError(f"`xi` must have 3 or 5 rows, found {xi.shape}")
    x = xi.copy()
    x[-1] = np.exp(xi[-1])
    return x


class LanderLift(Lift):
    """The lift for landing: psi(xi) = [xi; 1; q v; q |v|^2; exp(-beta h)].

    With xi = [r (d), v (d), zeta = ln m] and q = (1/2) rho0 S_ref C_D exp(-beta h - zeta) |v|
    (drag acceleration per unit velocity, 1/s), the features are

    - ``1``: the constant that carries gravity (an affine term in v');
    - ``q v`` (d entries, m/s^2): the drag acceleration vector (3.8) divided by m, the
      only nonlinear term of v' (``v' = a - q v - g``);
    - ``q |v|^2`` (m^2/s^3): the drag acceleration's magnitude times |v| (the rate at
      which drag removes kinetic energy per unit mass), which helps close the evolution
      of ``q v``;
    - ``exp(-beta h)``: the density ratio rho(h) / rho0.

    N = 2d + 1 + d + 3 lifted states (10 for the planar lander, 7 for the vertical one).

    Parameters
    ----------
    lander : VerticalLander or PlanarLander
        Supplies d and the air data (rho0, beta, S_ref, C_D).
    include_state : bool
        Prepend xi (default, so C = [I 0], Remark 2.1); the controller requires it.
    """

    def __init__(self, lander, *, include_state: bool = True):
        lander = _check_lander(lander)
        self.d = _dim(lander)
        self.n_states = 2 * self.d + 1
        self.include_state = bool(include_state)
        p = lander.params
        self.k_drag = 0.5 * p.rho0 * p.s_ref * p.c_d
        self.beta = p.beta

    def features(self, X):
        d = self.d
        h = X[d - 1]
        v = X[d:2 * d]
        zeta = X[2 * d]
        speed = np.sqrt(np.sum(v * v, axis=0))
        q = self.k_drag * np.exp(-self.beta * h - zeta) * speed
        return np.vstack([np.ones_like(h), q * v, q * speed ** 2, np.exp(-self.beta * h)])

    def names(self) -> list[str]:
        """Labels of the lifted coordinates."""
        r = ["h"] if self.d == 1 else ["x", "h"]
        v = ["v"] if self.d == 1 else ["v_x", "v_h"]
        qv = ["q v"] if self.d == 1 else ["q v_x", "q v_h"]
        head = r + v + ["ln m"] if self.include_state else []
        return head + ["1"] + qv + ["q |v|^2", "exp(-beta h)"]

    def __repr__(self):
        return f"LanderLift(d={self.d}, N={self.n_lift})"


# --------------------------------------------------------------------------- data
def landing_envelope(lander) -> dict:
    """Default box of initial states for the training data (SI units).

    Altitude 0..3500 m, speed 0..320 m/s, flight-path angle -115..-45 deg (planar; the
    vertical lander uses vertical velocities -320..+20 m/s), mass m_dry..m0.
    """
    _check_lander(lander)
    p = lander.params
    env = {"altitude": (0.0, 3500.0), "mass": (p.m_dry, p.m0)}
    if _dim(lander) == 2:
        env.update(speed=(0.0, 320.0), flight_path_angle_deg=(-115.0, -45.0),
                   downrange=(-300.0, 1300.0))
    else:
        env.update(velocity=(-320.0, 20.0))
    return env


def landing_data(lander, *, n_traj: int = 400, n_steps: int = 12, dt: float = 0.5,
                 seed=0, envelope: dict | None = None) -> Snapshots:
    """Snapshots of the true lander model under random thrust histories (2.30).

    Each of ``n_traj`` trajectories starts at a state drawn uniformly from ``envelope``
    (:func:`landing_envelope`) and flies ``n_steps`` control periods of length ``dt``
    with a random thrust held over each period: magnitude uniform in
    [thrust_min, thrust_max]; direction (planar) within +-35 deg of retrograde (or of the
    vertical at low speed). The states are stored in the controller's coordinates
    xi = [r, v, ln m] and the inputs as u = [a; sigma] with a = T / m (thrust acceleration at
    the start of the period, m/s^2) and sigma = |a|.

    Parameters
    ----------
    lander : VerticalLander or PlanarLander
        The true (nonlinear) model, integrated by RK4 over each period.
    n_traj, n_steps : int
    dt : float
        Control period, s.
    seed : int or numpy.random.Generator
    envelope : dict, optional
        Ranges as in :func:`landing_envelope` (missing keys take the defaults).

    Returns
    -------
    Snapshots
        X, Y of shape (2d+1, n_traj n_steps), U of shape (d+1, n_traj n_steps), ``dt``.
    """
    lander = _check_lander(lander)
    n_traj = check_int(n_traj, "n_traj", minimum=1)
    n_steps = check_int(n_steps, "n_steps", minimum=1)
    dt = check_positive(dt, "dt")
    env = landing_envelope(lander)
    if envelope is not None:
        if not isinstance(envelope, dict):
            raise ValueError(f"`envelope` must be a dict of (low, high) ranges, got "
                             f"{type(envelope).__name__}")
        bad = sorted(set(envelope) - set(env))
        if bad:
            raise ValueError(f"unknown `envelope` key(s) {bad}; valid keys are {sorted(env)}")
        env.update(envelope)
    rng = rng_from(seed)
    p = lander.params
    d = _dim(lander)

    def draw(key):
        lo, hi = env[key]
        return rng.uniform(lo, hi, n_traj)

    h, m = draw("altitude"), draw("mass")
    if d == 2:
        V, gam, s = draw("speed"), np.deg2rad(draw("flight_path_angle_deg")), draw("downrange")
        x = np.vstack([s, h, V * np.cos(gam), V * np.sin(gam), m])
    else:
        x = np.vstack([h, draw("velocity"), m])
    X, Y, U = [], [], []
    for _ in range(n_steps):
        mag = rng.uniform(p.thrust_min, p.thrust_max, n_traj)
        if d == 2:
            v = x[2:4]
            speed = np.hypot(v[0], v[1])
            retro = np.where(speed > 5.0, np.arctan2(-v[1], -v[0]), 0.5 * np.pi)
            ang = retro + np.deg2rad(rng.uniform(-35.0, 35.0, n_traj))
            T = mag * np.vstack([np.cos(ang), np.sin(ang)])
        else:
            T = mag[None, :]
        a = T / x[-1]
        x_next = lander.step(x, T, dt)
        X.append(log_mass_state(x))
        Y.append(log_mass_state(x_next))
        U.append(np.vstack([a, np.sqrt(np.sum(a * a, axis=0))]))
        x = x_next
    order = lambda L: np.stack(L, axis=2).reshape(L[0].shape[0], -1)  # noqa: E731
    return Snapshots(order(X), order(Y), order(U), dt=dt, n_traj=n_traj, n_steps=n_steps)


def fit_landing_model(lander, *, dt: float = 0.5, n_traj: int = 400, n_steps: int = 12,
                      seed=0, ridge: float = 1e-8) -> KoopmanPredictor:
    """Data (:func:`landing_data`) + lift (:class:`LanderLift`) + EDMD (2.37) in one call.

    Returns
    -------
    KoopmanPredictor
        z+ = A z + B u on z = psi(xi) (N = 10 planar, 7 vertical), u = [a; sigma], with
        ``model.dt = dt``. A fit takes well under a second.
    """
    data = landing_data(lander, n_traj=n_traj, n_steps=n_steps, dt=dt, seed=seed)
    return edmd(data, LanderLift(lander), ridge=ridge)


# --------------------------------------------------------------------------- horizon
def horizon_schedule(n_start: int, n_steps: int, *, shrink: bool = True,
                     n_min: int = 1) -> np.ndarray:
    """The prediction horizon Np used at each control step k = 0..n_steps-1.

    With ``shrink`` (the landing rule) the time to go falls by one period per step,
    Np_k = max(n_start - k, n_min), so the terminal condition stays at the same instant
    t_f = n_start dt. Without it Np_k = n_start for all k (a receding horizon of fixed
    length, whose end moves away as fast as time passes).

    Returns
    -------
    array of int, shape (n_steps,)
    """
    n_start = check_int(n_start, "n_start", minimum=1)
    n_steps = check_int(n_steps, "n_steps", minimum=0)
    n_min = check_int(n_min, "n_min", minimum=1)
    k = np.arange(n_steps)
    if not shrink:
        return np.full(n_steps, max(n_start, n_min), dtype=int)
    return np.maximum(n_start - k, n_min).astype(int)


def fuel_from_slack(sigma, dt: float, m0: float, isp: float, g0: float = 9.81) -> float:
    """Fuel (kg) burned by a thrust-acceleration profile with |a_k| = sigma_k (m/s^2).

    With zeta = ln m, zeta' = -|a| / (Isp g0), so zeta_f = zeta_0 - dt sum(sigma) / (Isp g0)
    is *linear* in the slacks, and the fuel is m0 - m_f = m0 (1 - exp(-dt sum(sigma) / (Isp g0))),
    a monotone function of the linear cost dt sum(sigma) the controller minimizes.

    Parameters
    ----------
    sigma : array, shape (T,)
        |a_k| = |T_k| / m_k on each period, m/s^2 (>= 0).
    dt : float
        Period, s.
    m0 : float
        Initial mass, kg.
    isp, g0 : float
        Specific impulse (s) and the standard gravity that defines it (m/s^2).
    """
    sigma = as_array(sigma, "sigma", ndim=1)
    if np.any(sigma < 0):
        raise ValueError("`sigma` must be >= 0 (it bounds |a|)")
    dt = check_positive(dt, "dt")
    m0 = check_positive(m0, "m0")
    c = check_positive(isp, "isp") * check_positive(g0, "g0")
    return float(m0 * (1.0 - np.exp(-dt * np.sum(sigma) / c)))


# --------------------------------------------------------------------------- controller
@dataclass
class _Plan:
    """One solution of the landing SOCP.

    Attributes
    ----------
    U : array, shape (Np, d+1)
        Planned inputs u_k = [a_k (m/s^2); sigma_k].
    Z : array, shape (Np+1, N)
        Predicted lifted states z_0 .. z_Np (rows); ``Z[:, :2d+1]`` is xi = [r, v, ln m].
    cost : float
        Optimal cost: dt sum(sigma) + terminal penalty (+ reserve and smoothing terms).
    status : str
        Clarabel's status (``"Solved"``, ...), prefixed ``"fallback:"`` if the altitude
        constraint had to be dropped.
    """

    U: np.ndarray
    Z: np.ndarray
    cost: float
    status: str


def _solved(plan) -> bool:
    status = plan.status.split(":")[-1]
    return status.startswith("Solved") or status.startswith("AlmostSolved")


class KoopmanLandingMPC:
    """Receding-horizon convex (SOCP) landing controller on a Koopman predictor.

    Parameters
    ----------
    model : KoopmanPredictor
        From :func:`fit_landing_model` (lift :class:`LanderLift`, input [a; sigma]).
    lander : VerticalLander or PlanarLander
        Supplies the thrust bounds, the dry mass and :meth:`~Lander.saturate`.
    target : float, optional
        Downrange of the pad, m (planar; default ``lander.reference_target``).
    reserve : float
        Thrust reserve r in [0, 0.5): moves k >= 1 of every plan may use at most
        (1 - r) T_max; the first move may use T_max.
    shrink_horizon : bool
        Time to go falls by dt per step (True, the landing rule) or stays Np (False).
    bias_correction : bool
        Estimate the one-step model error and add it to the prediction.
    bias_gain : float
        Filter gain g in (0, 1]: d_hat <- d_hat + g (e - d_hat).
    terminal_weight : (float, float)
        Soft terminal weights on the position error (1/m^2) and velocity error
        (s^2/m^2), in units of the fuel cost sum(sigma) dt (m/s of delta-v).
    touchdown_speed : float
        Terminal descent rate aimed at, m/s (the plan ends at h = 0 with v_h = -this).
    horizon_range : (float, float)
        Times to go (s) searched by the initial 1-D (golden-section) search for t_go.
    reserve_in_search : bool
        Apply the reserve also while searching t_go (default). With False, t_go is the
        time a full-thrust plan needs, too short for a plan that keeps the reserve: the
        closed loop then falls behind its plan and hovers at the end.
    form : {"sparse", "dense"}
        How the prediction enters the SOCP (see the module docstring).
    horizon_slack : int
        Also try horizons Np+1 .. Np+slack at every step and keep the cheapest (0: the
        strict shrinking rule; only used with ``shrink_horizon``).
    reserve_penalty : float
        Price w_s of the first move's use of the reserve, relative to the fuel price.
    smoothing : float
        Weight w_a of the thrust-acceleration smoothing term, (s/m)^2 per s.
    final_window, max_extensions : int
        In the last ``final_window`` periods the touchdown may slip by one period per
        step, at most ``max_extensions`` times per landing.

    Notes
    -----
    Call :meth:`reset` with the initial state (it searches t_go), then :meth:`control`
    once per period; :func:`land` does both. Each SOCP is solved by Clarabel (interior
    point). If it is infeasible (typically: the ground can no longer be avoided within the
    thrust bounds) it is solved again without the altitude constraint, so the vehicle
    lands as softly as the bounds allow, and the status is recorded as ``"fallback:..."``;
    if that fails too, ``RuntimeError`` names the solver status. Attributes after a run:
    ``plan`` (the last plan), ``horizons``, ``statuses``, ``step_times`` (s per control
    step), ``bias`` (the disturbance estimate d_hat), ``t_go_search`` (cost per Np).
    """

    def __init__(self, model, lander, *, target: float | None = None, reserve: float = 0.05,
                 shrink_horizon: bool = True, bias_correction: bool = True,
                 bias_gain: float = 0.5, terminal_weight=(10.0, 10.0),
                 touchdown_speed: float = 0.5, horizon_range=(4.0, 40.0),
                 form: str = "sparse", reserve_in_search: bool = True,
                 horizon_slack: int = 0, reserve_penalty: float = 2.0,
                 smoothing: float = 0.01, final_window: int = 4, max_extensions: int = 4):
        if not isinstance(model, KoopmanPredictor):
            raise ValueError(f"`model` must be a KoopmanPredictor (see fit_landing_model), got "
                             f"{type(model).__name__}")
        self.lander = _check_lander(lander)
        d = _dim(lander)
        self.d = d
        if not isinstance(model.lift, LanderLift) or model.lift.d != d:
            raise ValueError("`model` must be fitted on a LanderLift of this lander "
                             f"(d = {d}); see fit_landing_model")
        if not model.lift.include_state:
            raise ValueError("`model.lift` must include the state (include_state=True)")
        if model.n_inputs != d + 1:
            raise ShapeError(f"`model` must have {d + 1} inputs [a; sigma], found {model.n_inputs}")
        if model.dt is None:
            raise ValueError("`model.dt` is None: fit the model on data with a sampling time")
        self.model = model
        self.dt = float(model.dt)
        self.target = float(lander.reference_target if target is None else target)
        reserve = check_nonnegative(reserve, "reserve")
        if reserve >= 0.5:
            raise ValueError(f"`reserve` must be in [0, 0.5), got {reserve!r}")
        self.reserve = reserve
        self.shrink_horizon = bool(shrink_horizon)
        self.bias_correction = bool(bias_correction)
        self.bias_gain = check_positive(bias_gain, "bias_gain")
        if self.bias_gain > 1:
            raise ValueError(f"`bias_gain` must be in (0, 1], got {bias_gain!r}")
        tw = as_array(terminal_weight, "terminal_weight", ndim=1)
        if tw.shape != (2,) or np.any(tw <= 0):
            raise ValueError(f"`terminal_weight` must be two positive numbers (position, "
                             f"velocity), got {terminal_weight!r}")
        self.terminal_weight = tw
        self.touchdown_speed = check_nonnegative(touchdown_speed, "touchdown_speed")
        hr = as_array(horizon_range, "horizon_range", ndim=1)
        if hr.shape != (2,) or not (0 < hr[0] < hr[1]):
            raise ValueError(f"`horizon_range` must be (t_min, t_max) with 0 < t_min < t_max "
                             f"(s), got {horizon_range!r}")
        self.horizon_range = (float(hr[0]), float(hr[1]))
        if form not in ("sparse", "dense"):
            raise ValueError(f"`form` must be 'sparse' or 'dense', got {form!r}")
        self.form = form
        self.reserve_in_search = bool(reserve_in_search)
        self.horizon_slack = check_int(horizon_slack, "horizon_slack", minimum=0)
        self.reserve_penalty = check_nonnegative(reserve_penalty, "reserve_penalty")
        self.smoothing = check_nonnegative(smoothing, "smoothing")
        self.final_window = check_int(final_window, "final_window", minimum=0)
        self.max_extensions = check_int(max_extensions, "max_extensions", minimum=0)
        self.N = model.n_lift
        self.m = model.n_inputs
        self._n_max = int(np.ceil(self.horizon_range[1] / self.dt)) + 1
        self._dense = None
        import clarabel

        self._clarabel = clarabel
        self._settings = clarabel.DefaultSettings()
        self._settings.verbose = False
        self._settings.max_iter = 100
        self._settings.tol_gap_abs = 1e-6
        self._settings.tol_gap_rel = 1e-6
        self._reserve_on = True
        self._altitude_on = True
        self.solve_times: list[float] = []
        self.step_times: list[float] = []
        self.horizons: list[int] = []
        self.statuses: list[str] = []
        self.np_initial: int | None = None
        self.t_go_search: dict = {}
        self.reset_state()

    # ------------------------------------------------------------------ helpers
    def reset_state(self):
        """Forget the bias estimate, the last plan and the logs."""
        self.bias = np.zeros(self.N)
        self._prev = None
        self.plan: _Plan | None = None
        self.Np = None
        self._extensions = 0
        self.solve_times, self.step_times, self.horizons, self.statuses = [], [], [], []

    @property
    def xi_target(self) -> np.ndarray:
        """Terminal [r, v] aimed at: the pad at h = 0, v = (0, -touchdown_speed)."""
        d = self.d
        r = np.zeros(d)
        if d == 2:
            r[0] = self.target
        v = np.zeros(d)
        v[-1] = -self.touchdown_speed
        return np.concatenate([r, v])

    def _weights(self) -> np.ndarray:
        d = self.d
        return np.concatenate([np.full(d, self.terminal_weight[0]),
                               np.full(d, self.terminal_weight[1])])

    def _reserve_now(self) -> float:
        return self.reserve if self._reserve_on else 0.0

    def _bounds(self, Np, zeta_nom):
        p = self.lander.params
        reserve = self._reserve_now()
        scale = np.full(Np, 1.0 - reserve)
        scale[0] = 1.0
        e = np.exp(-zeta_nom[:Np])
        return p.thrust_max * e * scale, p.thrust_min * e          # c2, c1

    def _smoothing_matrix(self, Np, n_var, q):
        """(smoothing dt / 2) sum_k |a_k - a_{k-1}|^2 as P (n_var, n_var); a_{-1} is the
        last applied thrust acceleration (its linear term is added to q in place)."""
        w = self.smoothing * self.dt
        m, d = self.m, self.d
        if w == 0.0:
            return sparse.csc_matrix((n_var, n_var))
        rows, cols, vals = [], [], []
        for k in range(Np):
            for i in range(d):
                c = k * m + i
                rows.append(c)
                cols.append(c)
                vals.append(w * ((k > 0) + (k < Np - 1)))
                if k > 0:
                    rows += [c, c - m]
                    cols += [c - m, c]
                    vals += [-w, -w]
        # the k = 0 term |a_0 - a_prev|^2 (only when a previous move exists)
        if self._prev is not None:
            a_prev = self._prev[1][:d]
            for i in range(d):
                rows.append(i)
                cols.append(i)
                vals.append(w)
                q[i] -= w * a_prev[i]
        return sparse.csc_matrix((vals, (rows, cols)), shape=(n_var, n_var))

    def _disturbance_path(self, Np):
        """w_k = sum_{j<k} A^(k-1-j) d_hat, k = 0..Np: the bias's effect on z_k."""
        w = np.zeros((Np + 1, self.N))
        for k in range(Np):
            w[k + 1] = self.model.A @ w[k] + self.bias
        return w

    # ------------------------------------------------------------------ SOCP
    def solve(self, xi, Np: int, zeta_nom=None) -> _Plan:
        """Solve the landing SOCP from xi = [r, v, ln m] with horizon Np.

        Parameters
        ----------
        xi : array, shape (2d+1,)
        Np : int
            Horizon (steps); t_go = Np dt.
        zeta_nom : array, shape (Np+1,), optional
            ln m profile about which the thrust bounds are linearized (default: the
            full-thrust profile, the lowest mass reachable).

        Returns
        -------
        plan : _Plan with U (Np, d+1), the predicted lifted states Z (Np+1, N), the cost and
            the solver status.
        """
        xi = as_array(xi, "xi", ndim=1)
        if xi.shape != (2 * self.d + 1,):
            raise ShapeError(f"`xi` must have shape ({2 * self.d + 1},), found {xi.shape}")
        Np = check_int(Np, "Np", minimum=1)
        if zeta_nom is None:
            p = self.lander.params
            m_k = np.exp(xi[-1]) - p.alpha * p.thrust_max * self.dt * np.arange(Np + 1)
            zeta_nom = np.log(np.maximum(m_k, 0.5 * p.m_dry))
        zeta_nom = np.asarray(zeta_nom, float)
        if zeta_nom.shape != (Np + 1,):
            raise ShapeError(f"`zeta_nom` must have shape ({Np + 1},), found {zeta_nom.shape}")
        t0 = time.perf_counter()
        if self.form == "sparse":
            plan = self._solve_sparse(xi, Np, zeta_nom)
        else:
            plan = self._solve_dense(xi, Np, zeta_nom)
        self.solve_times.append(time.perf_counter() - t0)
        return plan

    def _cones_soc(self, Np, cols_sigma, cols_a, n_var):
        """Rows of the second-order cones |a_k| <= sigma_k (Clarabel: s = b - A x in K)."""
        m = self.m
        rows, cols = [], []
        for k in range(Np):
            rows.append(k * m)
            cols.append(cols_sigma[k])
            for i in range(self.d):
                rows.append(k * m + 1 + i)
                cols.append(cols_a[k, i])
        A = sparse.csc_matrix((-np.ones(len(rows)), (rows, cols)), shape=(Np * m, n_var))
        return A, [self._clarabel.SecondOrderConeT(m) for _ in range(Np)]

    def _run_solver(self, P, q, A, b, cones):
        sol = self._clarabel.DefaultSolver(P, q, A, b, cones, self._settings).solve()
        return np.asarray(sol.x, float), float(sol.obj_val), str(sol.status)

    def _solve_sparse(self, xi, Np, zeta_nom) -> _Plan:
        N, m, d = self.N, self.m, self.d
        A, B = self.model.A, self.model.B
        psi0 = self.model.lift(xi)
        nU = Np * m
        n_var = nU + Np * N + 2 * d + 1          # [u_0..u_{Np-1}, z_1..z_Np, e, s]
        iu = np.arange(Np) * m                   # first column of u_k
        iz = nU + np.arange(Np) * N              # first column of z_{k+1}
        # Predictor as equalities (2.39): z_{k+1} - A z_k - B u_k = d_hat.
        Aeq = sparse.hstack([-sparse.kron(sparse.identity(Np), sparse.csr_matrix(B)),
                             sparse.identity(Np * N)
                             - sparse.kron(sparse.eye(Np, k=-1), sparse.csr_matrix(A)),
                             sparse.csr_matrix((Np * N, 2 * d + 1))])
        beq = np.tile(self.bias, Np)
        beq[:N] += A @ psi0
        # Terminal error e = C z_Np - xi_target as variables (keeps the cost well scaled).
        ie = nU + Np * N
        Aterm = sparse.csr_matrix((np.r_[np.ones(2 * d), -np.ones(2 * d)],
                                   (np.r_[np.arange(2 * d), np.arange(2 * d)],
                                    np.r_[ie + np.arange(2 * d), iz[-1] + np.arange(2 * d)])),
                                  shape=(2 * d, n_var))
        Aeq = sparse.vstack([Aeq, Aterm])
        beq = np.concatenate([beq, -self.xi_target])
        # Linear inequalities, s = b - A x >= 0.
        c2, c1 = self._bounds(Np, zeta_nom)
        zi, hi = 2 * d, d - 1
        rows, cols, vals, b = [], [], [], []
        r = 0
        for k in range(Np):                      # sigma_k + c2 zeta_k <= c2 (1 + zeta_nom_k)
            rows.append(r)
            cols.append(iu[k] + d)
            vals.append(1.0)
            rhs = c2[k] * (1.0 + zeta_nom[k])
            if k == 0:
                rhs -= c2[k] * xi[zi]
            else:
                rows.append(r)
                cols.append(iz[k - 1] + zi)
                vals.append(c2[k])
            b.append(rhs)
            r += 1
        for k in range(Np):                      # -sigma_k - c1 zeta_k <= -c1 (1 + zeta_nom_k)
            rows.append(r)
            cols.append(iu[k] + d)
            vals.append(-1.0)
            rhs = -c1[k] * (1.0 + zeta_nom[k])
            if k == 0:
                rhs += c1[k] * xi[zi]
            else:
                rows.append(r)
                cols.append(iz[k - 1] + zi)
                vals.append(-c1[k])
            b.append(rhs)
            r += 1
        for k in range(Np if self._altitude_on else 0):   # -h_{k+1} <= 0
            rows.append(r)
            cols.append(iz[k] + hi)
            vals.append(-1.0)
            b.append(0.0)
            r += 1
        if d == 1:                               # vertical thrust points up: -a_k <= 0
            for k in range(Np):
                rows.append(r)
                cols.append(iu[k])
                vals.append(-1.0)
                b.append(0.0)
                r += 1
        # The first move's use of the reserve, s >= sigma_0 - (1 - r) T_max / m, s >= 0.
        rows += [r, r, r + 1]
        cols += [iu[0] + d, n_var - 1, n_var - 1]
        vals += [1.0, -1.0, -1.0]
        b += [(1.0 - self._reserve_now()) * c2[0], 0.0]
        r += 2
        Ain = sparse.csc_matrix((vals, (rows, cols)), shape=(r, n_var))
        Asoc, soc = self._cones_soc(Np, iu + d, iu[:, None] + np.arange(d)[None, :], n_var)
        Acon = sparse.vstack([Aeq, Ain, Asoc]).tocsc()
        bcon = np.concatenate([beq, np.asarray(b), np.zeros(Np * m)])
        cones = [self._clarabel.ZeroConeT(Np * N + 2 * d),
                 self._clarabel.NonnegativeConeT(r)] + soc
        # Cost: dt sum sigma + 1/2 e^T W e.
        q = np.zeros(n_var)
        q[iu + d] = self.dt
        q[-1] = self.reserve_penalty * self.dt
        diag = np.zeros(n_var)
        diag[ie:ie + 2 * d] = self._weights()
        P = sparse.diags(diag) + self._smoothing_matrix(Np, n_var, q)
        x, obj, status = self._run_solver(sparse.triu(P).tocsc(), q, Acon, bcon, cones)
        U = x[:nU].reshape(Np, m)
        Z = np.vstack([psi0, x[nU:ie].reshape(Np, N)])
        return _Plan(U, Z, obj, status)

    def _solve_dense(self, xi, Np, zeta_nom) -> _Plan:
        N, m, d = self.N, self.m, self.d
        if self._dense is None or self._dense[0] < Np:
            n = max(Np, self._n_max)
            self._dense = (n,) + prediction_matrices(self.model.A, self.model.B, n)  # (2.44)
        Abar = self._dense[1][:(Np + 1) * N]
        Bbar = self._dense[2][:(Np + 1) * N, :Np * m]
        psi0 = self.model.lift(xi)
        free = (Abar @ psi0).reshape(Np + 1, N) + self._disturbance_path(Np)
        Bk = Bbar.reshape(Np + 1, N, Np * m)      # z_k = free_k + Bk[k] U
        nU = Np * m
        isig = np.arange(Np) * m + d
        n_var = nU + 2 * d + 1                    # [U, e, s], e = C z_Np - xi_target
        S = Bk[Np, :2 * d]
        s0 = free[Np, :2 * d] - self.xi_target
        q = np.zeros(n_var)
        q[isig] = self.dt
        q[-1] = self.reserve_penalty * self.dt
        P = (sparse.diags(np.r_[np.zeros(nU), self._weights(), 0.0])        # 1/2 e^T W e
             + self._smoothing_matrix(Np, n_var, q))
        P = sparse.triu(P).tocsc()
        Aeq = np.hstack([-S, np.eye(2 * d), np.zeros((2 * d, 1))])     # e - S U = s0
        c2, c1 = self._bounds(Np, zeta_nom)
        Zk, zk0 = Bk[:Np, 2 * d], free[:Np, 2 * d]
        E = np.zeros((Np, nU))
        E[np.arange(Np), isig] = 1.0
        blocks = [(E + c2[:, None] * Zk, c2 * (1 + zeta_nom[:Np]) - c2 * zk0),
                  (-E - c1[:, None] * Zk, -c1 * (1 + zeta_nom[:Np]) + c1 * zk0),
                  (-Bk[1:, d - 1] if self._altitude_on else np.zeros((0, nU)),
                   free[1:, d - 1] if self._altitude_on else np.zeros(0))]
        if d == 1:
            Ea = np.zeros((Np, nU))
            Ea[np.arange(Np), np.arange(Np) * m] = -1.0
            blocks.append((Ea, np.zeros(Np)))
        Ain = np.vstack([blk[0] for blk in blocks])
        Ain = np.hstack([Ain, np.zeros((Ain.shape[0], 2 * d + 1))])
        Ares = np.zeros((2, n_var))              # s >= sigma_0 - (1 - r) T_max / m, s >= 0
        Ares[0, isig[0]], Ares[0, -1], Ares[1, -1] = 1.0, -1.0, -1.0
        Ain = np.vstack([Ain, Ares])
        bin_ = np.concatenate([blk[1] for blk in blocks]
                              + [[(1.0 - self._reserve_now()) * c2[0], 0.0]])
        iu = np.arange(Np) * m
        Asoc, soc = self._cones_soc(Np, isig, iu[:, None] + np.arange(d)[None, :], n_var)
        Acon = sparse.vstack([sparse.csc_matrix(Aeq), sparse.csc_matrix(Ain), Asoc]).tocsc()
        bcon = np.concatenate([s0, bin_, np.zeros(Np * m)])
        cones = [self._clarabel.ZeroConeT(2 * d),
                 self._clarabel.NonnegativeConeT(Ain.shape[0])] + soc
        x, obj, status = self._run_solver(P, q, Acon, bcon, cones)
        U = x[:nU]
        Z = free + np.einsum("kij,j->ki", Bk, U)
        return _Plan(U.reshape(Np, m), Z, obj, status)

    # ------------------------------------------------------------------ time to go
    def _solve_twice(self, xi, Np):
        plan = self.solve(xi, Np)
        if _solved(plan):
            plan = self.solve(xi, Np, plan.Z[:, 2 * self.d])  # relinearize about the plan
        return plan

    def search_horizon(self, xi) -> int:
        """1-D search for the time to go: the Np (in ``horizon_range``) of least cost.

        Costs J(Np) (fuel + terminal penalty; inf if the SOCP is not solved) are minimized
        by an integer golden-section search over Np in [floor(t_min / dt), ceil(t_max / dt)],
        which ends by evaluating every Np of the last bracket (at most 4). Results go to
        ``self.t_go_search``.
        """
        lo = max(1, int(np.floor(self.horizon_range[0] / self.dt)))
        hi = max(lo + 1, int(np.ceil(self.horizon_range[1] / self.dt)))
        costs: dict[int, float] = {}

        def J(n):
            if n not in costs:
                plan = self.solve(xi, n)
                costs[n] = plan.cost if _solved(plan) else np.inf
            return costs[n]

        self._reserve_on = self.reserve_in_search
        try:
            a, b = lo, hi                  # integer golden-section search on J(Np)
            invphi = (np.sqrt(5.0) - 1.0) / 2.0
            while b - a > 3:
                c = int(round(b - invphi * (b - a)))
                e = int(round(a + invphi * (b - a)))
                if c == e:
                    e = c + 1
                if J(c) <= J(e):
                    b = e
                else:
                    a = c
            best = min(range(a, b + 1), key=J)
        finally:
            self._reserve_on = True        # restored even if a solve raises
        if not np.isfinite(costs[best]):
            raise RuntimeError("no time to go in `horizon_range` gives a solvable landing problem")
        self.t_go_search = dict(sorted(costs.items()))
        return best

    # ------------------------------------------------------------------ loop interface
    def reset(self, x0) -> int:
        """Start a landing from the physical state x0: clear the bias, search t_go.

        Returns
        -------
        Np : int, the initial horizon (t_go = Np dt).
        """
        x0 = self.lander.check_state(x0, "x0")
        self.reset_state()
        xi = log_mass_state(x0)
        self.Np = self.search_horizon(xi)
        self.np_initial = self.Np
        self.plan = self._solve_twice(xi, self.Np)
        return self.Np

    def _plan_from(self, xi, Np) -> _Plan:
        """Solve with horizon Np, linearized about the last plan's ln m profile; if the
        problem is infeasible, solve it again without the altitude constraint."""
        zeta_nom = np.full(Np + 1, xi[-1])
        if self.plan is not None:
            prev = self.plan.Z[1:, 2 * self.d]
            n = min(Np + 1, prev.size)
            zeta_nom[:n] = prev[:n]
            zeta_nom[n:] = prev[-1]
            zeta_nom += xi[-1] - zeta_nom[0]
        plan = self.solve(xi, Np, zeta_nom)
        if not _solved(plan):
            # Infeasible (e.g. the ground cannot be avoided within the thrust bounds):
            # drop the altitude constraint and land as softly as the bounds allow.
            self._altitude_on = False
            try:
                plan = self.solve(xi, Np, zeta_nom)
            finally:
                self._altitude_on = True
            plan.status = "fallback:" + plan.status
            if not _solved(plan):
                raise RuntimeError(f"the landing SOCP failed with status {plan.status}")
        return plan

    def control(self, x) -> np.ndarray:
        """Thrust command (N) for the measured physical state x, one control period.

        Updates the bias estimate from the last move, solves the SOCP with the current
        horizon (linearized about the last plan's ln m profile), saturates the first move
        with the engine bounds and shrinks the horizon.
        """
        if self.Np is None:
            raise RuntimeError("call reset(x0) before control(x)")
        t0 = time.perf_counter()
        x = as_array(x, "x", ndim=1)
        if x.shape != (self.lander.n_states,):
            raise ShapeError(f"`x` must have shape ({self.lander.n_states},), found {x.shape}")
        xi = log_mass_state(x)
        A, B = self.model.A, self.model.B
        psi = self.model.lift(xi)
        if self._prev is not None and self.bias_correction:
            psi_prev, u_prev = self._prev
            e = psi - (A @ psi_prev + B @ u_prev)
            self.bias = self.bias + self.bias_gain * (e - self.bias)
        candidates = [self.Np]
        if self.shrink_horizon:
            slack = self.horizon_slack
            if self.Np <= self.final_window and self._extensions < self.max_extensions:
                slack = max(slack, 1)       # final phase: t_f may move one period later
            candidates += [self.Np + j for j in range(1, slack + 1)]
        plans = [self._plan_from(xi, n) for n in candidates]
        plan = min(plans, key=lambda pl: pl.cost if _solved(pl) else np.inf)
        Np = plan.U.shape[0]
        if Np > candidates[0]:
            self._extensions += 1
        self.plan = plan
        self.statuses.append(plan.status)
        self.horizons.append(Np)
        a0 = plan.U[0, :self.d]
        mass = float(x[-1])
        thrust = self.lander.saturate(mass * a0)
        a_app = thrust / mass
        self._prev = (psi, np.concatenate([a_app, [np.linalg.norm(a_app)]]))
        if self.shrink_horizon:
            self.Np = max(Np - 1, 1)
        self.step_times.append(time.perf_counter() - t0)
        return thrust

    def __call__(self, t, x) -> np.ndarray:
        """Policy form ``thrust(t, x)`` for :meth:`Lander.simulate_until_touchdown`."""
        return self.control(x)

    def __repr__(self):
        return (f"KoopmanLandingMPC(d={self.d}, N={self.N}, dt={self.dt}, reserve={self.reserve}, "
                f"shrink_horizon={self.shrink_horizon}, bias_correction={self.bias_correction}, "
                f"form={self.form!r})")


def land(controller: KoopmanLandingMPC, x0, *, t_max: float = 60.0) -> LandingRun:
    """Fly one landing: ``controller.reset(x0)`` and then the receding-horizon loop
    (Algorithm 1) on the controller's lander until touchdown, an empty tank or ``t_max``.

    The plant is :meth:`Lander.advance` (RK4 over each period, thrust saturation, the
    touchdown instant found inside the period).

    Returns
    -------
    LandingRun
        With ``solve_times`` (s per control step) and ``info`` holding the horizons, the
        solver statuses, the initial t_go and the t_go search costs.
    """
    if not isinstance(controller, KoopmanLandingMPC):
        raise ValueError(f"`controller` must be a KoopmanLandingMPC, got "
                         f"{type(controller).__name__}")
    lander = controller.lander
    t_max = check_positive(t_max, "t_max")
    x = lander.check_state(x0, "x0").copy()
    controller.reset(x)
    search_time = float(sum(controller.solve_times))
    run = lander.simulate_until_touchdown(x, lambda t, x: controller.control(x), controller.dt,
                                          t_max=t_max, stop_on_empty_tank=True,
                                          target=controller.target)
    info = {"horizons": list(controller.horizons), "statuses": list(controller.statuses),
            "np_initial": controller.np_initial,
            "t_go_initial": controller.np_initial * controller.dt,
            "t_go_search": dict(controller.t_go_search), "search_time": search_time,
            "bias": controller.bias.copy()}
    return dataclasses.replace(run, solve_times=np.asarray(controller.step_times), info=info)


@dataclass
class CampaignResult:
    """Runs of a dispersion campaign, each scored against its own optimum.

    Attributes
    ----------
    x0s : array, shape (n, K)
    runs : list of LandingRun
    plans : list of LandingPlan or None
        The fuel-optimal reference of each start (:func:`koopedu.landing.fuel_optimal`).
    reports : list of LandingReport
        :func:`koopedu.landing.score` of each run against its plan.
    """

    x0s: np.ndarray
    runs: list
    plans: list
    reports: list = field(default_factory=list)

    @property
    def summary(self):
        """:func:`koopedu.landing.campaign_summary` of the reports (``.table()`` prints it)."""
        return campaign_summary(self.reports)

    @property
    def step_times(self) -> np.ndarray:
        """Controller time per control step over all runs, s."""
        return np.concatenate([np.asarray(r.solve_times, float) for r in self.runs])


def optimum_for(lander, x0, *, t_go_hint: float | None = None, **kwargs):
    """:func:`koopedu.landing.fuel_optimal` from x0; if its default t_f grid finds no
    feasible point (it can miss the narrow window just above the minimum landing time),
    retry with ``t_f_bracket = (0.8, 1.25) * t_go_hint``."""
    try:
        return fuel_optimal(lander, x0, **kwargs)
    except ValueError:
        if t_go_hint is None:
            raise
        return fuel_optimal(lander, x0, t_f_bracket=(0.8 * t_go_hint, 1.25 * t_go_hint), **kwargs)


def run_campaign(controller: KoopmanLandingMPC, x0s, *, optimum: bool = True,
                 t_max: float = 60.0) -> CampaignResult:
    """Land from each column of ``x0s`` and score each run against its own optimum.

    Parameters
    ----------
    controller : KoopmanLandingMPC
        Reused for every start (:func:`land` resets it).
    x0s : array, shape (n, K)
        Initial states, e.g. from :func:`koopedu.landing.dispersed_initial_states`.
    optimum : bool
        Compute each start's fuel-optimal plan (:func:`optimum_for`) and score against it;
        False scores without an optimum (no fuel gap).
    t_max : float
        Time limit per landing, s.

    Returns
    -------
    CampaignResult
    """
    if not isinstance(controller, KoopmanLandingMPC):
        raise ValueError(f"`controller` must be a KoopmanLandingMPC, got "
                         f"{type(controller).__name__}")
    x0s = as_array(x0s, "x0s", ndim=2)
    lander = controller.lander
    if x0s.shape[0] != lander.n_states:
        raise ShapeError(f"`x0s` must have shape ({lander.n_states}, K), found {x0s.shape}")
    runs, plans, reports = [], [], []
    for k in range(x0s.shape[1]):
        run = land(controller, x0s[:, k], t_max=t_max)
        plan = None
        if optimum:
            kw = {"target": controller.target} if lander.kind == "planar" else {}
            plan = optimum_for(lander, x0s[:, k], t_go_hint=run.info["t_go_initial"], **kw)
        runs.append(run)
        plans.append(plan)
        reports.append(score(run, optimum=plan))
    return CampaignResult(x0s, runs, plans, reports)
