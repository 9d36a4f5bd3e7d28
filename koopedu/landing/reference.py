"""Fuel-optimal landing references: convex optimization and the exact 1-D bang-bang.

**Convex reference** (:func:`fuel_optimal`), the formulation of Acikmese and Ploen (2007)
and Blackmore et al. (2010), applied to the landers of :mod:`koopedu.systems.lander`.
With position r, velocity v (d = 1 or 2 components, altitude last), z = ln m, the thrust
acceleration u = T / m and the slack sigma >= |u|, the dynamics

    r' = v,   v' = u + a_ext(t),   z' = -alpha sigma        (alpha = 1 / (Isp g0))

are linear; a_ext = gravity g(h) + drag acceleration. The thrust bounds
rho1 <= |T| <= rho2 become rho1 e^-z <= sigma <= rho2 e^-z, convexified about
z0(t) = ln(m0 - alpha rho2 t) (the lightest possible mass at t; lossless convexification):

    rho1 e^-z0 (1 - (z - z0) + (z - z0)^2 / 2) <= sigma <= rho2 e^-z0 (1 - (z - z0)),
    ln(m0 - alpha rho2 t) <= z <= ln(m0 - alpha rho1 t),   z >= ln(m_dry)

(both bounds are inner approximations for z >= z0, so the plan respects the true bounds).
The cost sum sigma dt = ln(m0 / m_f) / alpha is the fuel. Dynamics are discretized exactly
for a piecewise-linear (first-order-hold) u on N intervals of length dt = t_f / N::

    v_{k+1} = v_k + dt (a_k + a_{k+1}) / 2
    r_{k+1} = r_k + dt v_k + dt^2 (a_k / 3 + a_{k+1} / 6)
    z_{k+1} = z_k - alpha dt (sigma_k + sigma_{k+1}) / 2

Constraints: the initial state, r_N = target (altitude 0), v_N = 0 (vertical touchdown at
rest; optionally a vertical touchdown speed up to ``final_speed``), altitude >= 0, and an
optional glide slope.

Drag (and the altitude dependence of gravity) makes the problem nonconvex. **Successive
convexification**: a_ext is evaluated along the previous plan (fixed, a known disturbance)
and the convex problem is solved again, until the fuel changes by less than ``fuel_rtol``
(0.1 %). **Free final time**: an outer 1-D search over t_f (a scan upward from a lower
bound on the landing time, then golden section around its best point; t_f below the
minimum landing time is infeasible).
Finally the plan is **checked** by flying its thrust (interpolated linearly) open loop on
the nonlinear model; the terminal position and velocity errors are reported.

**Bang-bang** (:func:`bang_bang`): for the vertical lander the minimum-fuel landing is
lowest thrust, then full thrust (Meditch 1964); the switch time t_s is found by root
finding on the nonlinear model so that, with full thrust after t_s, the velocity reaches
0 exactly at h = 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from .._validation import check_int, check_nonnegative, check_positive
from ..systems.lander import Lander, PlanarLander, VerticalLander

__all__ = ["LandingPlan", "fuel_optimal", "bang_bang"]

_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0


@dataclass
class LandingPlan:
    """A planned (open-loop) landing.

    Attributes
    ----------
    t : array, shape (K+1,)
        Node times, s (``t[0] = 0``, ``t[-1] = t_f``).
    x : array, shape (n, K+1)
        Planned states at the nodes, in the lander's state order
        (``[h, v, m]`` or ``[x, h, v_x, v_h, m]``).
    thrust : array, shape (m, K+1)
        Thrust at the nodes, N; linear in between (first-order hold). For
        :func:`bang_bang`, the switch time appears twice in ``t`` so the profile is a step.
    fuel : float
        Fuel used, kg (m0 - m(t_f), from the plan).
    t_f : float
        Final time, s.
    target : float
        Downrange of the pad, m (0.0 vertical).
    kind : str
        ``"vertical"`` or ``"planar"``.
    method : str
        ``"convex"`` or ``"bang_bang"``.
    status : str
        Solver status of the last solve (``"optimal"``), or ``"root_found"`` for bang-bang.
    iterations : int
        Successive-convexification iterations at the final t_f (0 for bang-bang).
    n_solves : int
        Convex problems solved in total (all t_f evaluated).
    x_check : array, shape (n, K+1)
        The nonlinear model flown open loop with ``thrust``.
    position_error : float
        |r(t_f) - target| of ``x_check``, m.
    velocity_error : float
        |v(t_f)| of ``x_check``, m/s.
    fuel_check : float
        Fuel used by ``x_check``, kg.
    convexification_gap : float
        max_k (sigma_k - |u_k|) / sigma_k: 0 when the convexification is lossless.
    switch_time : float or None
        Bang-bang switch from lowest to full thrust, s.
    search : list of (float, float)
        (t_f, fuel) pairs evaluated by the free-final-time search (fuel inf: infeasible).
    """

    t: np.ndarray
    x: np.ndarray
    thrust: np.ndarray
    fuel: float
    t_f: float
    target: float
    kind: str
    method: str
    status: str
    iterations: int = 0
    n_solves: int = 0
    x_check: np.ndarray | None = None
    position_error: float = float("nan")
    velocity_error: float = float("nan")
    fuel_check: float = float("nan")
    convexification_gap: float = 0.0
    switch_time: float | None = None
    search: list = field(default_factory=list)

    @property
    def thrust_magnitude(self) -> np.ndarray:
        """|T| at the nodes, N, shape (K+1,)."""
        return np.sqrt(np.sum(self.thrust**2, axis=0))

    def thrust_at(self, t, x=None) -> np.ndarray:
        """The planned thrust at time(s) t (s), linear between nodes and held after t_f;
        shape (m,) for a scalar t, (m, len(t)) otherwise. The state ``x`` is ignored, so
        the method is itself an open-loop policy:
        ``lander.simulate_until_touchdown(x0, plan.thrust_at, dt)``."""
        tt = np.atleast_1d(np.asarray(t, float))
        out = np.vstack([np.interp(tt, self.t, row) for row in self.thrust])
        return out[:, 0] if np.ndim(t) == 0 else out

    def summary(self) -> str:
        """One line: fuel, t_f and the check on the nonlinear model."""
        return (f"{self.method} {self.kind}: fuel {self.fuel:.1f} kg, t_f {self.t_f:.3f} s, "
                f"check on the nonlinear model: miss {self.position_error:.2f} m, "
                f"|v_f| {self.velocity_error:.2f} m/s, fuel {self.fuel_check:.1f} kg")


# ---------------------------------------------------------------------- convex problem
_PROBLEMS: dict = {}


def _build_problem(d: int, N: int, glide: bool):
    """The parametrized (DPP) convex problem for d position components and N intervals."""
    import cvxpy as cp

    K = N + 1
    P = dict(
        dt=cp.Parameter(nonneg=True), dt_half=cp.Parameter(nonneg=True),
        dt2_3=cp.Parameter(nonneg=True), dt2_6=cp.Parameter(nonneg=True),
        adt_half=cp.Parameter(nonneg=True),
        dv_ext=cp.Parameter((d, N)), dr_ext=cp.Parameter((d, N)), dz0=cp.Parameter(N),
        c_lo=cp.Parameter(K, nonneg=True), c_hi=cp.Parameter(K, nonneg=True),
        w_min=cp.Parameter(K), w_max=cp.Parameter(K),
        r0=cp.Parameter(d), v0=cp.Parameter(d), rf=cp.Parameter(d),
        vf_lo=cp.Parameter(d), vf_hi=cp.Parameter(d),
    )
    r, v, u = cp.Variable((d, K)), cp.Variable((d, K)), cp.Variable((d, K))
    sigma, w = cp.Variable(K), cp.Variable(K)
    cons = [
        v[:, 1:] == v[:, :-1] + P["dt_half"] * (u[:, :-1] + u[:, 1:]) + P["dv_ext"],
        r[:, 1:] == r[:, :-1] + P["dt"] * v[:, :-1] + P["dt2_3"] * u[:, :-1]
        + P["dt2_6"] * u[:, 1:] + P["dr_ext"],
        w[1:] == w[:-1] - P["dz0"] - P["adt_half"] * (sigma[:-1] + sigma[1:]),
        r[:, 0] == P["r0"], v[:, 0] == P["v0"], w[0] == 0.0,
        r[:, N] == P["rf"], v[:, N] >= P["vf_lo"], v[:, N] <= P["vf_hi"],
        r[d - 1, :] >= 0.0,
        sigma >= cp.multiply(P["c_lo"], 1.0 - w + 0.5 * cp.square(w)),
        sigma <= cp.multiply(P["c_hi"], 1.0 - w),
        w >= P["w_min"], w <= P["w_max"],
    ]
    if d == 1:
        cons += [u[0] >= 0.0, u[0] <= sigma]  # the vertical engine pushes up only
    else:
        cons += [cp.norm(u, 2, axis=0) <= sigma]
    if glide:
        P["tan_gs"] = cp.Parameter(nonneg=True)
        P["x_pad"] = cp.Parameter()
        dist = cp.Variable(K)  # |x - x_pad|, written with two inequalities to stay DPP
        cons += [dist >= r[0, :] - P["x_pad"], dist >= P["x_pad"] - r[0, :],
                 P["tan_gs"] * dist <= r[1, :]]
    cost = P["dt"] * (cp.sum(sigma) - 0.5 * sigma[0] - 0.5 * sigma[N])
    prob = cp.Problem(cp.Minimize(cost), cons)
    return prob, P, dict(r=r, v=v, u=u, sigma=sigma, w=w)


def _get_problem(d, N, glide):
    key = (d, N, glide)
    if key not in _PROBLEMS:
        _PROBLEMS[key] = _build_problem(d, N, glide)
    return _PROBLEMS[key]


def _external_accel(lander: Lander, r, v, m):
    """Gravity + drag acceleration along a plan (d, K): a_ext = -g(h) e_h - D/m v/|v|."""
    p = lander.params
    h = np.maximum(r[-1], 0.0)
    speed = np.sqrt(np.sum(v * v, axis=0))
    a = -(0.5 * p.density(h) * p.s_ref * p.c_d * speed / m) * v
    a[-1] -= p.gravity(h)
    return a


def _split_state(lander: Lander, x0):
    if isinstance(lander, PlanarLander):
        return x0[0:2].copy(), x0[2:4].copy(), float(x0[4])
    return x0[0:1].copy(), x0[1:2].copy(), float(x0[2])


def _solve_fixed_tf(lander, x0, target, t_f, N, a_ext, *, glide_slope_deg, final_speed,
                    max_iter, fuel_rtol, solver):
    """Successive convexification at a fixed t_f. Returns (sol dict or None, a_ext, n_solves)."""
    import cvxpy as cp

    p = lander.params
    r0, v0, m0 = _split_state(lander, x0)
    d = r0.size
    prob, P, V = _get_problem(d, N, glide_slope_deg is not None)
    dt = t_f / N
    t = np.linspace(0.0, t_f, N + 1)
    alpha = p.alpha
    m_low = np.maximum(m0 - alpha * p.thrust_max * t, p.m_dry)
    z0 = np.log(m_low)
    m_high = np.maximum(m0 - alpha * p.thrust_min * t, 1e-9 * m0)
    P["dt"].value = dt
    P["dt_half"].value = 0.5 * dt
    P["dt2_3"].value = dt * dt / 3.0
    P["dt2_6"].value = dt * dt / 6.0
    P["adt_half"].value = 0.5 * alpha * dt
    P["dz0"].value = np.diff(z0)
    P["c_lo"].value = p.thrust_min * np.exp(-z0)
    P["c_hi"].value = p.thrust_max * np.exp(-z0)
    P["w_min"].value = np.maximum(0.0, np.log(p.m_dry) - z0)
    P["w_max"].value = np.log(m_high) - z0
    P["r0"].value = r0
    P["v0"].value = v0
    rf = np.zeros(d)
    if d == 2:
        rf[0] = target
    P["rf"].value = rf
    vf_lo = np.zeros(d)
    vf_lo[-1] = -final_speed  # only a vertical touchdown speed is allowed
    P["vf_lo"].value = vf_lo
    P["vf_hi"].value = np.zeros(d)
    if glide_slope_deg is not None:
        P["tan_gs"].value = np.tan(np.deg2rad(glide_slope_deg))
        P["x_pad"].value = target
    fuel_prev = None
    sol = None
    n_solves = 0
    for it in range(1, max_iter + 1):
        P["dv_ext"].value = 0.5 * dt * (a_ext[:, :-1] + a_ext[:, 1:])
        P["dr_ext"].value = dt * dt * (a_ext[:, :-1] / 3.0 + a_ext[:, 1:] / 6.0)
        try:
            prob.solve(solver=solver)
        except cp.error.SolverError:
            return None, a_ext, n_solves + 1
        n_solves += 1
        if prob.status not in ("optimal", "optimal_inaccurate"):
            return None, a_ext, n_solves
        r, v, w = V["r"].value, V["v"].value, V["w"].value
        m = np.exp(w + z0)
        fuel = m0 - m[-1]
        sol = dict(t=t, r=r.copy(), v=v.copy(), u=V["u"].value.copy(), m=m,
                   sigma=V["sigma"].value.copy(), fuel=fuel, status=prob.status, iterations=it)
        a_ext = _external_accel(lander, r, v, m)
        if fuel_prev is not None and abs(fuel - fuel_prev) <= fuel_rtol * abs(fuel):
            break
        fuel_prev = fuel
    return sol, a_ext, n_solves


def _resample(a, N):
    """Resample a (d, K') profile on normalized time to N+1 nodes."""
    s_old = np.linspace(0.0, 1.0, a.shape[1])
    s_new = np.linspace(0.0, 1.0, N + 1)
    return np.vstack([np.interp(s_new, s_old, row) for row in a])


def _check_lander(lander):
    if not isinstance(lander, (VerticalLander, PlanarLander)):
        raise ValueError(f"`lander` must be a VerticalLander or PlanarLander instance, got "
                         f"{lander!r}")


def fuel_optimal(lander: Lander, x0=None, *, target: float | None = None,
                 t_f: float | None = None, t_f_bracket: tuple[float, float] | None = None,
                 n_nodes: int = 60, t_f_step: float = 0.05, t_f_tol: float = 0.01,
                 fuel_rtol: float = 1e-3, max_iter: int = 15,
                 glide_slope_deg: float | None = None, final_speed: float = 0.0,
                 solver: str = "CLARABEL",
                 check_substeps: int = 20) -> LandingPlan:
    """Minimum-fuel landing with free final time, by convex optimization (CVXPY).

    Lossless convexification of the thrust bounds, successive convexification of drag and
    altitude-dependent gravity, an outer search over t_f, and a check on the nonlinear
    model (see the module docstring for the equations).

    Parameters
    ----------
    lander : VerticalLander or PlanarLander
    x0 : array, shape (n,), optional
        Initial state (default: ``lander.reference_initial_state()``).
    target : float, optional
        Downrange of the pad, m (planar only; default ``lander.reference_target``, 1 km).
    t_f : float, optional
        Fix the final time (s) instead of searching it.
    t_f_bracket : (float, float), optional
        Search t_f in this interval (s) by golden section only, skipping the scan: the
        fast option when a good bracket is known (e.g. from a neighbouring solve).
        Default: scan upward from a lower bound on the landing time (the stopping time
        at full thrust) in steps of ``t_f_step`` (relative) until the fuel, feasible at
        last, starts to rise; then golden section on the last three scan points.
    n_nodes : int
        Number of intervals N (N + 1 nodes). 60 gives about 0.1 % of the N = 400 fuel.
    t_f_step : float
        Relative step of the t_f scan (0.05: each point 5 % later than the previous).
        Fine enough not to step over the narrow feasible window of a start that can
        barely land (the planar case has about 5 s of window above 19.2 s).
    t_f_tol : float
        Width (s) at which the golden-section search stops.
    fuel_rtol : float
        Successive convexification stops when the fuel changes by less than this (relative).
    max_iter : int
        Maximum successive-convexification iterations per t_f.
    glide_slope_deg : float, optional
        Planar only: keep h >= tan(angle) |x - target| (a glide-slope cone).
    final_speed : float
        Allowed vertical touchdown speed, m/s: v_h(t_f) in [-final_speed, 0] and
        v_x(t_f) = 0 (vertical touchdown). Default 0: land at rest (planar reference
        case: 5401 kg at t_f = 19.32 s). ``final_speed=1.0`` reproduces the IPOPT re-solve
        of REFERENCES.md s.4 (5383 kg at 19.26 s).
    solver : str
        CVXPY conic solver (default Clarabel).
    check_substeps : int
        RK4 sub-steps per interval when flying the plan on the nonlinear model.

    Returns
    -------
    LandingPlan
        ``.fuel`` (kg), ``.t_f`` (s), ``.t`` (K+1,), ``.x`` (n, K+1), ``.thrust`` (m, K+1).

    Raises
    ------
    ValueError
        Bad arguments, or no feasible landing in the searched t_f range.

    Examples
    --------
    >>> import koopedu as ke
    >>> plan = ke.landing.fuel_optimal(ke.PlanarLander())      # REFERENCES.md s.4 case
    >>> 5383 <= plan.fuel <= 5411 and 19.2 <= plan.t_f <= 19.6
    True
    """
    _check_lander(lander)
    x0 = lander.reference_initial_state() if x0 is None else lander.check_state(x0, "x0")
    N = check_int(n_nodes, "n_nodes", minimum=5)
    t_f_step = check_positive(t_f_step, "t_f_step")
    max_iter = check_int(max_iter, "max_iter", minimum=1)
    fuel_rtol = check_positive(fuel_rtol, "fuel_rtol")
    t_f_tol = check_positive(t_f_tol, "t_f_tol")
    check_substeps = check_int(check_substeps, "check_substeps", minimum=1)
    import cvxpy as cp

    if not isinstance(solver, str) or solver.upper() not in cp.installed_solvers():
        # else cvxpy's SolverError would be read as "infeasible" by the t_f search
        raise ValueError(f"`solver` must be an installed CVXPY solver "
                         f"{cp.installed_solvers()}, got {solver!r}")
    if isinstance(lander, PlanarLander):
        target = lander.reference_target if target is None else float(target)
        if not np.isfinite(target):
            raise ValueError(f"`target` must be finite, got {target!r}")
    else:
        if target not in (None, 0.0):
            raise ValueError("`target` (downrange) has no meaning for the VerticalLander; "
                             f"leave it None, got {target!r}")
        if glide_slope_deg is not None:
            raise ValueError("`glide_slope_deg` applies to the PlanarLander only")
        target = 0.0
    if glide_slope_deg is not None and not 0.0 <= float(glide_slope_deg) < 90.0:
        raise ValueError(f"`glide_slope_deg` must be in [0, 90), got {glide_slope_deg!r}")
    p = lander.params
    r0, v0, m0 = _split_state(lander, x0)
    final_speed = check_nonnegative(final_speed, "final_speed")
    opts = dict(glide_slope_deg=glide_slope_deg, final_speed=final_speed, max_iter=max_iter,
                fuel_rtol=fuel_rtol, solver=solver)

    # initial guess of the external acceleration: gravity at the initial altitude + drag of x0
    a_guess = np.repeat(_external_accel(lander, r0[:, None], v0[:, None], np.array([m0])),
                        N + 1, axis=1)
    cache: dict[float, tuple] = {}
    state = dict(a=a_guess, n_solves=0)

    def evaluate(tf):
        tf = float(tf)
        if tf in cache:
            return cache[tf][0]
        sol, a_new, ns = _solve_fixed_tf(lander, x0, target, tf, N, state["a"], **opts)
        state["n_solves"] += ns
        fuel = np.inf if sol is None else sol["fuel"]
        cache[tf] = (fuel, sol)
        if sol is not None:
            best = min((v[0] for v in cache.values()), default=np.inf)
            if fuel <= best:
                state["a"] = a_new  # warm start the next t_f from the best plan so far
        return fuel

    if t_f is not None:
        t_f = check_positive(t_f, "t_f")
        evaluate(t_f)
        best_tf = t_f
    else:
        if t_f_bracket is None:
            a_max = p.thrust_max / m0
            t_lo = max(0.5, 0.9 * np.linalg.norm(v0) / a_max)
            t_hi = (m0 - p.m_dry) / (p.alpha * max(p.thrust_min, 1e-3 * p.thrust_max))
            t_hi = max(t_hi, 2.0 * t_lo)
            # Scan upward from the lower bound: infeasible (inf) until the minimum landing
            # time, then the fuel falls and rises again; stop once it rises and bracket
            # the minimum by the last three points. A uniform grid over [t_lo, t_hi] can
            # step right over a narrow feasible window.
            grid, fuels = [], []
            tf = t_lo
            while tf <= t_hi * (1.0 + t_f_step):
                grid.append(min(tf, t_hi))
                fuels.append(evaluate(grid[-1]))
                if len(fuels) >= 2 and np.isfinite(fuels[-2]) and fuels[-1] > fuels[-2]:
                    break
                if grid[-1] >= t_hi:
                    break
                tf *= 1.0 + t_f_step
            if not np.any(np.isfinite(fuels)):
                raise ValueError(f"no feasible landing found for t_f in [{t_lo:.2f}, "
                                 f"{t_hi:.2f}] s ({len(grid)} points) from x0 = {x0.tolist()}: "
                                 "the vehicle cannot stop in time, or the tank is too small")
            i = int(np.argmin(fuels))
            lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        else:
            if np.ndim(t_f_bracket) != 1 or len(t_f_bracket) != 2:
                raise ValueError(f"`t_f_bracket` must be (low, high) in s, got {t_f_bracket!r}")
            lo, hi = (check_positive(b, "t_f_bracket") for b in t_f_bracket)
            if lo >= hi:
                raise ValueError(f"`t_f_bracket` must be (low, high) with low < high, got "
                                 f"{t_f_bracket!r}")
        # golden section; an infeasible (inf) point lies left of the feasible region
        c, dd = hi - _GOLDEN * (hi - lo), lo + _GOLDEN * (hi - lo)
        fc, fd = evaluate(c), evaluate(dd)
        while hi - lo > t_f_tol:
            if fc <= fd and np.isfinite(fc):
                hi, dd, fd = dd, c, fc
                c = hi - _GOLDEN * (hi - lo)
                fc = evaluate(c)
            else:
                lo, c, fc = c, dd, fd
                dd = lo + _GOLDEN * (hi - lo)
                fd = evaluate(dd)
        feasible = {k: v for k, v in cache.items() if np.isfinite(v[0])}
        if not feasible:
            raise ValueError(f"no feasible landing found for t_f in [{lo:.2f}, {hi:.2f}] s "
                             f"from x0 = {x0.tolist()}")
        best_tf = min(feasible, key=lambda k: feasible[k][0])
    fuel, sol = cache[best_tf]
    if sol is None:
        raise ValueError(f"the landing with fixed t_f = {best_tf} s is infeasible from "
                         f"x0 = {x0.tolist()}")
    search = sorted((k, v[0]) for k, v in cache.items())
    return _make_plan(lander, sol, target, best_tf, state["n_solves"], search, check_substeps)


def _make_plan(lander, sol, target, t_f, n_solves, search, check_substeps):
    m = sol["m"]
    thrust = sol["u"] * m  # T = u m at the nodes
    x = np.vstack([sol["r"], sol["v"], m])  # [r, v, m] is the state order of both landers
    norm_u = np.sqrt(np.sum(sol["u"] ** 2, axis=0))
    gap = float(np.max((sol["sigma"] - norm_u) / np.maximum(sol["sigma"], 1e-12)))
    plan = LandingPlan(t=sol["t"], x=x, thrust=thrust, fuel=float(sol["fuel"]), t_f=float(t_f),
                       target=float(target), kind=lander.kind, method="convex",
                       status=sol["status"], iterations=sol["iterations"], n_solves=n_solves,
                       convexification_gap=gap, search=search)
    _check_plan(lander, plan, check_substeps)
    return plan


def _check_plan(lander, plan, substeps):
    Xs = lander.simulate_plan(plan, substeps=substeps)
    xf = Xs[:, -1]
    plan.x_check = Xs
    plan.position_error = float(np.hypot(lander.downrange(xf) - plan.target,
                                         lander.altitude(xf)))
    plan.velocity_error = float(np.linalg.norm(lander.velocity(xf)))
    plan.fuel_check = float(Xs[-1, 0] - Xs[-1, -1])


# ---------------------------------------------------------------------- bang-bang
def bang_bang(lander: VerticalLander, x0=None, *, n_samples: int = 200,
              rtol: float = 1e-10) -> LandingPlan:
    """Exact minimum-fuel vertical landing: lowest thrust until t_s, then full thrust.

    Minimum-fuel vertical descent with bounded thrust is bang-bang (Meditch 1964). The
    switch time t_s is the root of h(t_v(t_s)) = 0, where t_v is the instant the velocity
    reaches 0 under full thrust after t_s, computed on the nonlinear model (3.13) with
    ``scipy.integrate.solve_ivp`` (relative tolerance ``rtol``) and a velocity event.
    REFERENCES.md s.4: from h0 = 3000 m, v0 = -200 m/s, 4740.8 kg, t_f = 20.59 s,
    t_s = 8.02 s; from h0 = 1500 m, 3996.3 kg, t_f = 13.50 s.

    Parameters
    ----------
    lander : VerticalLander
    x0 : array, shape (3,), optional
        [h0 (m), v0 (m/s, < 0 descending), m0 (kg)]; default the reference state.
    n_samples : int
        Nodes of the returned plan on each arc.
    rtol : float
        Integration tolerance.

    Returns
    -------
    LandingPlan
        ``method="bang_bang"``, ``switch_time`` = t_s; ``t`` holds t_s twice (step).

    Raises
    ------
    ValueError
        If ``lander`` is not vertical, or no switch time lands the vehicle (full thrust
        from the start cannot stop it above ground, or the tank runs dry).
    """
    if not isinstance(lander, VerticalLander):
        raise ValueError(f"`lander` must be a VerticalLander (bang-bang is the 1-D solution), "
                         f"got {type(lander).__name__}")
    x0 = lander.reference_initial_state() if x0 is None else lander.check_state(x0, "x0")
    n_samples = check_int(n_samples, "n_samples", minimum=2)
    rtol = check_positive(rtol, "rtol")
    p = lander.params

    def rhs(T):
        u = np.array([T])
        return lambda t, x: lander.f(x, u)

    def stop(t, x):
        return x[1]

    stop.terminal, stop.direction = True, 1.0

    def ground(t, x):
        return x[0]

    ground.terminal, ground.direction = True, -1.0

    def dry(t, x):
        return x[2] - p.m_dry

    dry.terminal, dry.direction = True, -1.0
    t_long = 10.0 * p.fuel_capacity / (p.alpha * max(p.thrust_min, 1e-9)) + 1e3

    def flight(ts, dense=False):
        """Lowest thrust to ts, then full thrust until v = 0 (or ground / dry tank)."""
        arcs = []
        x = x0
        if ts > 0:
            s1 = solve_ivp(rhs(p.thrust_min), (0.0, ts), x, rtol=rtol, atol=1e-9,
                           events=(ground, dry), dense_output=dense)
            arcs.append(s1)
            if s1.status == 1:  # ground or dry tank before the switch
                return s1.t[-1], s1.y[:, -1], arcs, "early"
            x = s1.y[:, -1]
        s2 = solve_ivp(rhs(p.thrust_max), (ts, ts + t_long), x, rtol=rtol, atol=1e-9,
                       events=(stop, dry), dense_output=dense)
        arcs.append(s2)
        if s2.t_events[0].size:
            return s2.t_events[0][0], s2.y_events[0][0], arcs, "stopped"
        return s2.t[-1], s2.y[:, -1], arcs, "dry"

    def height_at_stop(ts):
        _, xs, _, how = flight(ts)
        return xs[0] if how == "stopped" else -1e9  # crashed or dry: too late a switch

    if x0[1] >= 0:
        raise ValueError(f"`x0`: bang-bang needs a descending vehicle (v0 < 0), got v0 = {x0[1]!r}")
    h_full = height_at_stop(0.0)
    if h_full < 0:
        raise ValueError(f"no bang-bang landing from x0 = {x0.tolist()}: even full thrust "
                         "from the start does not stop the vehicle above ground (or the tank "
                         "runs dry first)")
    # t_s upper end: time to reach the ground at lowest thrust
    s_free = solve_ivp(rhs(p.thrust_min), (0.0, t_long), x0, rtol=rtol, atol=1e-9,
                       events=(ground, dry))
    t_hi = s_free.t[-1]
    ts = brentq(height_at_stop, 0.0, t_hi, xtol=1e-12, rtol=1e-14) if h_full > 0 else 0.0
    t_f, xf, arcs, how = flight(ts, dense=True)
    if how != "stopped":
        raise ValueError("bang-bang: the tank runs dry before the vehicle stops")
    n1 = n_samples if ts > 0 else 0
    t1 = np.linspace(0.0, ts, n1) if n1 else np.empty(0)
    t2 = np.linspace(ts, t_f, n_samples)
    X1 = arcs[0].sol(t1) if n1 else np.empty((3, 0))
    X2 = arcs[-1].sol(t2)
    X2[:, -1] = xf
    t = np.concatenate([t1, t2])
    X = np.hstack([X1, X2])
    thrust = np.concatenate([np.full(t1.size, p.thrust_min), np.full(t2.size, p.thrust_max)])
    plan = LandingPlan(t=t, x=X, thrust=thrust[None, :], fuel=float(x0[2] - xf[2]),
                       t_f=float(t_f), target=0.0, kind="vertical", method="bang_bang",
                       status="root_found", switch_time=float(ts))
    plan.x_check = X
    plan.position_error = float(abs(xf[0]))
    plan.velocity_error = float(abs(xf[1]))
    plan.fuel_check = plan.fuel
    return plan

