"""The landing second-order cone program at a fixed final time (the inner problem of
:func:`koopedu.landing.fuel_optimal`).

Lossless convexification (Acikmese and Ploen 2007; Blackmore, Acikmese and Scharf 2010),
applied to the landers of :mod:`koopedu.systems.lander` (thesis 3.7). Position r,
velocity v (d = 1 or 2 components, altitude last), z = ln m, thrust acceleration
u = T / m and the slack sigma >= |u|::

    r' = v,   v' = u + a_ext(t),   z' = -alpha sigma        (alpha = 1 / (Isp g0))

with a_ext = gravity g(h) + drag acceleration, fixed along the previous plan
(successive convexification). The thrust bounds rho1 <= |T| <= rho2, convexified about
z0(t) = ln(m0 - alpha rho2 t)::

    rho1 e^-z0 (1 - (z - z0) + (z - z0)^2 / 2) <= sigma <= rho2 e^-z0 (1 - (z - z0))

Both are inner approximations for z >= z0, so the plan respects the true bounds. The
vertical engine pushes up only, so there |T| = T and u = sigma exactly (no slack: the
1-D thrust set [rho1, rho2] is already convex).

**Discretization.** u and a_ext are piecewise linear (first-order hold) on N intervals
of length dt = t_f / N, and the dynamics are integrated exactly::

    v_{k+1} = v_k + dt (a_k + a_{k+1}) / 2
    r_{k+1} = r_k + dt v_k + dt^2 (a_k / 3 + a_{k+1} / 6)
    z_{k+1} = z_k - alpha dt (sigma_k + sigma_{k+1}) / 2        (a = u + a_ext)

**Between the nodes.** With a linear in time on an interval, the position is a cubic in
theta = (t - t_k) / dt, fixed by its end values and slopes (cubic Hermite):
r(theta) = sum_j b_j B_j(theta) in the Bernstein basis B_j of degree 3, with control
points::

    b_0 = r_k,   b_1 = r_k + dt v_k / 3,   b_2 = r_{k+1} - dt v_{k+1} / 3,   b_3 = r_{k+1}

Since the B_j are >= 0 and sum to 1, a cubic whose four control points are >= 0 is >= 0
on the whole interval (the convex-hull property). The rows ``b_1, b_2 >= 0`` of the
altitude (and of h -+ tan(gamma) (x - x_pad) for the glide slope) are linear in the node
states, so the continuous path of the discretized dynamics stays above the ground (and
inside the cone) by construction, not only at the nodes. The rows are exact on the last
interval of a landing at rest (there b_2 = b_3 = 0 and the cubic is >= 0 if and only if
b_0, b_1 >= 0), conservative elsewhere: at an inner node they ask h_k >= dt |v_k| / 3.
They also imply the node rows b_0 = h_k >= 0, which are therefore not written, so the
problem has N - 1 rows more than one constrained at the nodes only.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable
from contextlib import contextmanager

import numpy as np

from ..systems.lander import Lander, PlanarLander

__all__ = ["ProblemCache", "PROBLEMS", "SOLVER_OPTIONS", "build_problem", "external_accel", "split_state",
           "solve_fixed_tf"]


def build_problem(d: int, N: int, glide: bool):
    """The parametrized (DPP) convex problem for d position components and N intervals.

    Returns ``(problem, parameters, variables)``; the variables are r, v, u (d, N+1),
    sigma and w = z - z0 (N+1,), columns are the nodes.
    """
    import cvxpy as cp

    K = N + 1
    P = dict(
        dt=cp.Parameter(nonneg=True), dt_half=cp.Parameter(nonneg=True),
        dt_3=cp.Parameter(nonneg=True),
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
    h, vh = r[d - 1, :], v[d - 1, :]
    cons = [
        v[:, 1:] == v[:, :-1] + P["dt_half"] * (u[:, :-1] + u[:, 1:]) + P["dv_ext"],
        r[:, 1:] == r[:, :-1] + P["dt"] * v[:, :-1] + P["dt2_3"] * u[:, :-1]
        + P["dt2_6"] * u[:, 1:] + P["dr_ext"],
        w[1:] == w[:-1] - P["dz0"] - P["adt_half"] * (sigma[:-1] + sigma[1:]),
        r[:, 0] == P["r0"], v[:, 0] == P["v0"], w[0] == 0.0,
        r[:, N] == P["rf"], v[:, N] >= P["vf_lo"], v[:, N] <= P["vf_hi"],
        # above ground between the nodes (b_1, b_2 >= 0); at the nodes too, since at an
        # inner node the two rows add up to 2 h_k >= 0 (h_0 >= 0 and h_N = 0 are given)
        h[:-1] + P["dt_3"] * vh[:-1] >= 0.0,
        h[1:] - P["dt_3"] * vh[1:] >= 0.0,
        sigma >= cp.multiply(P["c_lo"], 1.0 - w + 0.5 * cp.square(w)),
        sigma <= cp.multiply(P["c_hi"], 1.0 - w),
        w >= P["w_min"], w <= P["w_max"],
    ]
    if d == 1:
        cons += [u[0] == sigma]  # the vertical engine pushes up only: |T| = T
    else:
        cons += [cp.norm(u, 2, axis=0) <= sigma]
    if glide:
        # h >= tan(gamma) |x - x_pad| as the two cubics g = h -+ tan(gamma) (x - x_pad) >= 0,
        # each by its four Bernstein control points; tan_xp = tan(gamma) x_pad and
        # dt3_tan = tan(gamma) dt / 3 keep the rows DPP (no product of two parameters)
        P["tan_gs"], P["tan_xp"] = cp.Parameter(nonneg=True), cp.Parameter()
        P["dt3_tan"] = cp.Parameter(nonneg=True)
        for s in (1.0, -1.0):
            g = h - s * P["tan_gs"] * r[0, :] + s * P["tan_xp"]
            g_dot_dt_3 = P["dt_3"] * vh - s * P["dt3_tan"] * v[0, :]  # dt g' / 3
            cons += [g[0] >= 0.0, g[:-1] + g_dot_dt_3[:-1] >= 0.0, g[1:] - g_dot_dt_3[1:] >= 0.0]
    cost = P["dt"] * (cp.sum(sigma) - 0.5 * sigma[0] - 0.5 * sigma[N])
    prob = cp.Problem(cp.Minimize(cost), cons)
    return prob, P, dict(r=r, v=v, u=u, sigma=sigma, w=w)


class ProblemCache:
    """A bounded, thread-safe pool of built problems, least recently used evicted first.

    Building a CVXPY problem costs far more than solving it, so problems are kept between
    calls, keyed by ``(d, N, glide)``. A search *checks a problem out* for its whole
    duration (:meth:`checkout`); a second search that needs the same key meanwhile (in
    another thread, or re-entrantly from a callback) gets another copy, so no search ever
    sees another's parameters. Checked-in problems beyond ``maxsize`` are dropped, oldest
    first.

    Parameters
    ----------
    build : callable
        ``build(*key)`` returns a new problem.
    maxsize : int
        Most idle problems kept.

    Examples
    --------
    >>> cache = ProblemCache(lambda *key: object(), maxsize=2)
    >>> with cache.checkout(("a",)) as p1, cache.checkout(("a",)) as p2:
    ...     p1 is p2                      # in use: a second copy is built
    False
    >>> len(cache), cache.builds
    (2, 2)
    """

    def __init__(self, build: Callable, maxsize: int = 8):
        if isinstance(maxsize, bool) or not isinstance(maxsize, int) or maxsize < 1:
            raise ValueError(f"`maxsize` must be an integer >= 1, got {maxsize!r}")
        self._build = build
        self.maxsize = maxsize
        self._idle: OrderedDict = OrderedDict()  # key -> list of idle problems
        self._lock = threading.Lock()
        self.builds = 0  # problems built so far

    def __len__(self) -> int:
        """Idle problems held."""
        with self._lock:
            return sum(len(v) for v in self._idle.values())

    def keys(self) -> list:
        """Keys of the idle problems, least recently used first."""
        with self._lock:
            return list(self._idle)

    def clear(self) -> None:
        with self._lock:
            self._idle.clear()

    @contextmanager
    def checkout(self, key):
        """Lend a problem for ``key`` (reused or newly built); returned to the pool on exit."""
        with self._lock:
            stack = self._idle.get(key)
            item = stack.pop() if stack else None
            if stack is not None and not stack:
                del self._idle[key]
            if item is None:
                self.builds += 1
        if item is None:
            item = self._build(*key)
        try:
            yield item
        finally:
            with self._lock:
                self._idle.setdefault(key, []).append(item)
                self._idle.move_to_end(key)
                while sum(len(v) for v in self._idle.values()) > self.maxsize:
                    oldest = next(iter(self._idle))
                    self._idle[oldest].pop(0)
                    if not self._idle[oldest]:
                        del self._idle[oldest]


PROBLEMS = ProblemCache(build_problem, maxsize=8)

# Clarabel's default feasibility tolerance (1e-8, relative to data of size ~1e3) leaves
# the touchdown velocity rows violated by ~1e-6 m/s; 1e-10 costs no measurable time
SOLVER_OPTIONS = {"CLARABEL": dict(tol_feas=1e-10)}


def external_accel(lander: Lander, r, v, m) -> np.ndarray:
    """Gravity + drag acceleration (m/s^2) along a plan: a_ext = -g(h) e_h - D/m v/|v|.

    r, v : (d, K) positions (m) and velocities (m/s), m : (K,) masses (kg); returns (d, K).
    """
    p = lander.params
    h = np.maximum(r[-1], 0.0)
    speed = np.sqrt(np.sum(v * v, axis=0))
    a = -(0.5 * p.density(h) * p.s_ref * p.c_d * speed / m) * v
    a[-1] -= p.gravity(h)
    return a


def split_state(lander: Lander, x0):
    """(r0 (d,), v0 (d,), m0) of a lander state."""
    if isinstance(lander, PlanarLander):
        return x0[0:2].copy(), x0[2:4].copy(), float(x0[4])
    return x0[0:1].copy(), x0[1:2].copy(), float(x0[2])


def _bind(P, lander, x0, target, t_f, N, glide_slope_deg, final_speed):
    """Write every parameter of a fixed-t_f problem but the external acceleration (so no
    earlier solve's values can leak in). Returns the node times (N+1,) and z0 (N+1,)."""
    p = lander.params
    r0, v0, m0 = split_state(lander, x0)
    d = r0.size
    dt = t_f / N
    t = np.linspace(0.0, t_f, N + 1)
    alpha = p.alpha
    m_low = np.maximum(m0 - alpha * p.thrust_max * t, p.m_dry)
    z0 = np.log(m_low)
    m_high = np.maximum(m0 - alpha * p.thrust_min * t, 1e-9 * m0)
    P["dt"].value = dt
    P["dt_half"].value = 0.5 * dt
    P["dt_3"].value = dt / 3.0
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
        tan_gs = np.tan(np.deg2rad(glide_slope_deg))
        P["tan_gs"].value = tan_gs
        P["tan_xp"].value = tan_gs * target
        P["dt3_tan"].value = tan_gs * dt / 3.0
    return t, z0


def _bind_external(P, a_ext, dt):
    """The external-acceleration terms of the discretized dynamics, from a_ext (d, N+1)."""
    P["dv_ext"].value = 0.5 * dt * (a_ext[:, :-1] + a_ext[:, 1:])
    P["dr_ext"].value = dt * dt * (a_ext[:, :-1] / 3.0 + a_ext[:, 1:] / 6.0)


def solve_fixed_tf(problem, lander, x0, target, t_f, N, a_ext, *, glide_slope_deg,
                   final_speed, max_iter, fuel_rtol, solver):
    """Successive convexification at a fixed t_f on a checked-out ``problem``.

    Returns ``(sol, a_ext, n_solves)``: ``sol`` is a dict of the last plan (node arrays,
    columns are time) or None if a solve failed, was infeasible or returned non-finite
    values; ``a_ext`` (d, N+1) is the external acceleration along the last plan.
    """
    import cvxpy as cp

    prob, P, V = problem
    m0 = float(x0[-1])
    fuel_prev = None
    sol = None
    n_solves = 0
    # the problem is checked out to this search alone: bind it once per t_f
    t, z0 = _bind(P, lander, x0, target, t_f, N, glide_slope_deg, final_speed)
    for it in range(1, max_iter + 1):
        _bind_external(P, a_ext, t_f / N)
        n_solves += 1
        try:
            prob.solve(solver=solver, **SOLVER_OPTIONS.get(solver.upper(), {}))
        except cp.error.SolverError:
            return None, a_ext, n_solves
        if prob.status not in ("optimal", "optimal_inaccurate"):
            return None, a_ext, n_solves
        vals = {k: V[k].value for k in ("r", "v", "u", "sigma", "w")}
        if any(x is None or not np.all(np.isfinite(x)) for x in vals.values()):
            return None, a_ext, n_solves  # a solver "success" without a usable plan
        r, v, w = vals["r"], vals["v"], vals["w"]
        m = np.exp(w + z0)
        fuel = m0 - m[-1]
        sol = dict(t=t, r=r.copy(), v=v.copy(), u=vals["u"].copy(), m=m,
                   sigma=vals["sigma"].copy(), fuel=fuel, status=prob.status, iterations=it)
        a_ext = external_accel(lander, r, v, m)
        if fuel_prev is not None and abs(fuel - fuel_prev) <= fuel_rtol * abs(fuel):
            break
        fuel_prev = fuel
    return sol, a_ext, n_solves
