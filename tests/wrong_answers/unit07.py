"""Typical wrong answers to unit 07's exercises (see ``tests/wrong_answers/__init__.py``)."""

WRONG = {
    "unit07.vertical_socp": {
        "wrapper of the library's reference": '''
def vertical_socp(x0, t_f, N, params, a_ext=None):
    return ke.landing.vertical_socp(x0, t_f, N, params, a_ext)
''',
        "NaN, not inf, for an infeasible landing": '''
def vertical_socp(x0, t_f, N, params, a_ext=None):
    """Minimum-fuel 1-D landing in t_f s (N intervals): (fuel kg, X (3, N+1) = [h; v; m])."""
    import cvxpy as cp
    p = params
    dt = t_f / N
    if a_ext is None:
        a_ext = np.full(N, -p.gravity(x0[0]))
    z0 = np.log(np.maximum(x0[2] - p.alpha * p.thrust_max * dt * np.arange(N), 1.0))
    h, v, z = cp.Variable(N + 1), cp.Variable(N + 1), cp.Variable(N + 1)
    a, sigma = cp.Variable(N), cp.Variable(N)
    acc = a + a_ext
    cons = [h[0] == x0[0], v[0] == x0[1], z[0] == np.log(x0[2]),
            h[1:] == h[:-1] + v[:-1] * dt + acc * dt**2 / 2,
            v[1:] == v[:-1] + acc * dt,
            z[1:] == z[:-1] - p.alpha * sigma * dt,
            a >= 0, a <= sigma,
            sigma >= p.thrust_min * cp.exp(-z[:-1]),
            sigma <= cp.multiply(p.thrust_max * np.exp(-z0), 1 - (z[:-1] - z0)),
            h >= 0, h[N] == 0, v[N] == 0]
    prob = cp.Problem(cp.Minimize(dt * cp.sum(sigma)), cons)
    prob.solve(solver="CLARABEL")
    if prob.status not in ("optimal", "optimal_inaccurate"):
        return np.nan, None
    m = np.exp(z.value)
    return float(x0[2] - m[-1]), np.vstack([h.value, v.value, m])
''',
        "the ground left out (no h >= 0: the plan may fly below the surface)": '''
def vertical_socp(x0, t_f, N, params, a_ext=None):
    """Minimum-fuel 1-D landing in t_f s (N intervals): (fuel kg, X (3, N+1) = [h; v; m])."""
    import cvxpy as cp
    p = params
    dt = t_f / N
    if a_ext is None:
        a_ext = np.full(N, -p.gravity(x0[0]))
    z0 = np.log(np.maximum(x0[2] - p.alpha * p.thrust_max * dt * np.arange(N), 1.0))
    h, v, z = cp.Variable(N + 1), cp.Variable(N + 1), cp.Variable(N + 1)
    a, sigma = cp.Variable(N), cp.Variable(N)
    acc = a + a_ext
    cons = [h[0] == x0[0], v[0] == x0[1], z[0] == np.log(x0[2]),
            h[1:] == h[:-1] + v[:-1] * dt + acc * dt**2 / 2,
            v[1:] == v[:-1] + acc * dt,
            z[1:] == z[:-1] - p.alpha * sigma * dt,
            a >= 0, a <= sigma,
            sigma >= p.thrust_min * cp.exp(-z[:-1]),
            sigma <= cp.multiply(p.thrust_max * np.exp(-z0), 1 - (z[:-1] - z0)),
            h[N] == 0, v[N] == 0]
    prob = cp.Problem(cp.Minimize(dt * cp.sum(sigma)), cons)
    prob.solve(solver="CLARABEL")
    if prob.status not in ("optimal", "optimal_inaccurate"):
        return np.inf, None
    m = np.exp(z.value)
    return float(x0[2] - m[-1]), np.vstack([h.value, v.value, m])
''',
        "thrust may point down (no a >= 0)": '''
def vertical_socp(x0, t_f, N, params, a_ext=None):
    """Minimum-fuel 1-D landing in t_f s (N intervals): (fuel kg, X (3, N+1) = [h; v; m])."""
    import cvxpy as cp
    p = params
    dt = t_f / N
    if a_ext is None:
        a_ext = np.full(N, -p.gravity(x0[0]))
    z0 = np.log(np.maximum(x0[2] - p.alpha * p.thrust_max * dt * np.arange(N), 1.0))
    h, v, z = cp.Variable(N + 1), cp.Variable(N + 1), cp.Variable(N + 1)
    a, sigma = cp.Variable(N), cp.Variable(N)
    acc = a + a_ext
    cons = [h[0] == x0[0], v[0] == x0[1], z[0] == np.log(x0[2]),
            h[1:] == h[:-1] + v[:-1] * dt + acc * dt**2 / 2,
            v[1:] == v[:-1] + acc * dt,
            z[1:] == z[:-1] - p.alpha * sigma * dt,
            a <= sigma,
            sigma >= p.thrust_min * cp.exp(-z[:-1]),
            sigma <= cp.multiply(p.thrust_max * np.exp(-z0), 1 - (z[:-1] - z0)),
            h >= 0, h[N] == 0, v[N] == 0]
    prob = cp.Problem(cp.Minimize(dt * cp.sum(sigma)), cons)
    prob.solve(solver="CLARABEL")
    if prob.status not in ("optimal", "optimal_inaccurate"):
        return np.inf, None
    m = np.exp(z.value)
    return float(x0[2] - m[-1]), np.vstack([h.value, v.value, m])
''',
        "Euler step for the altitude (h+ = h + v dt)": '''
import cvxpy as cp
def vertical_socp(x0, t_f, N, params, a_ext=None):
    p = params
    dt = t_f / N
    if a_ext is None:
        a_ext = np.full(N, -p.gravity(x0[0]))
    z0 = np.log(np.maximum(x0[2] - p.alpha * p.thrust_max * dt * np.arange(N), 1.0))
    h, v, z = cp.Variable(N + 1), cp.Variable(N + 1), cp.Variable(N + 1)
    a, sigma = cp.Variable(N), cp.Variable(N)
    acc = a + a_ext
    cons = [h[0] == x0[0], v[0] == x0[1], z[0] == np.log(x0[2]),
            h[1:] == h[:-1] + v[:-1] * dt,
            v[1:] == v[:-1] + acc * dt,
            z[1:] == z[:-1] - p.alpha * sigma * dt,
            a >= 0, a <= sigma,
            sigma >= p.thrust_min * cp.exp(-z[:-1]),
            sigma <= cp.multiply(p.thrust_max * np.exp(-z0), 1 - (z[:-1] - z0)),
            h >= 0, h[N] == 0, v[N] == 0]
    prob = cp.Problem(cp.Minimize(dt * cp.sum(sigma)), cons)
    prob.solve(solver="CLARABEL")
    if prob.status != "optimal":
        return np.inf, None
    m = np.exp(z.value)
    return float(x0[2] - m[-1]), np.vstack([h.value, v.value, m])
''',
        "the thrust lower bound dropped (the engine may switch off)": '''
import cvxpy as cp
def vertical_socp(x0, t_f, N, params, a_ext=None):
    p = params
    dt = t_f / N
    if a_ext is None:
        a_ext = np.full(N, -p.gravity(x0[0]))
    z0 = np.log(np.maximum(x0[2] - p.alpha * p.thrust_max * dt * np.arange(N), 1.0))
    h, v, z = cp.Variable(N + 1), cp.Variable(N + 1), cp.Variable(N + 1)
    a, sigma = cp.Variable(N), cp.Variable(N)
    acc = a + a_ext
    cons = [h[0] == x0[0], v[0] == x0[1], z[0] == np.log(x0[2]),
            h[1:] == h[:-1] + v[:-1] * dt + acc * dt**2 / 2,
            v[1:] == v[:-1] + acc * dt,
            z[1:] == z[:-1] - p.alpha * sigma * dt,
            a >= 0, a <= sigma,
            sigma <= cp.multiply(p.thrust_max * np.exp(-z0), 1 - (z[:-1] - z0)),
            h >= 0, h[N] == 0, v[N] == 0]
    prob = cp.Problem(cp.Minimize(dt * cp.sum(sigma)), cons)
    prob.solve(solver="CLARABEL")
    if prob.status != "optimal":
        return np.inf, None
    m = np.exp(z.value)
    return float(x0[2] - m[-1]), np.vstack([h.value, v.value, m])
''',
        "the sign of gravity (a_ext = +g)": '''
import cvxpy as cp
def vertical_socp(x0, t_f, N, params, a_ext=None):
    p = params
    dt = t_f / N
    if a_ext is None:
        a_ext = np.full(N, p.gravity(x0[0]))
    z0 = np.log(np.maximum(x0[2] - p.alpha * p.thrust_max * dt * np.arange(N), 1.0))
    h, v, z = cp.Variable(N + 1), cp.Variable(N + 1), cp.Variable(N + 1)
    a, sigma = cp.Variable(N), cp.Variable(N)
    acc = a + a_ext
    cons = [h[0] == x0[0], v[0] == x0[1], z[0] == np.log(x0[2]),
            h[1:] == h[:-1] + v[:-1] * dt + acc * dt**2 / 2,
            v[1:] == v[:-1] + acc * dt,
            z[1:] == z[:-1] - p.alpha * sigma * dt,
            a >= 0, a <= sigma,
            sigma >= p.thrust_min * cp.exp(-z[:-1]),
            sigma <= cp.multiply(p.thrust_max * np.exp(-z0), 1 - (z[:-1] - z0)),
            h >= 0, h[N] == 0, v[N] == 0]
    prob = cp.Problem(cp.Minimize(dt * cp.sum(sigma)), cons)
    prob.solve(solver="CLARABEL")
    if prob.status != "optimal":
        return np.inf, None
    m = np.exp(z.value)
    return float(x0[2] - m[-1]), np.vstack([h.value, v.value, m])
''',
        "linearized mass m = m0 (1 + zeta - zeta0)": '''
import cvxpy as cp
def vertical_socp(x0, t_f, N, params, a_ext=None):
    p = params
    dt = t_f / N
    if a_ext is None:
        a_ext = np.full(N, -p.gravity(x0[0]))
    z0 = np.log(np.maximum(x0[2] - p.alpha * p.thrust_max * dt * np.arange(N), 1.0))
    h, v, z = cp.Variable(N + 1), cp.Variable(N + 1), cp.Variable(N + 1)
    a, sigma = cp.Variable(N), cp.Variable(N)
    acc = a + a_ext
    cons = [h[0] == x0[0], v[0] == x0[1], z[0] == np.log(x0[2]),
            h[1:] == h[:-1] + v[:-1] * dt + acc * dt**2 / 2,
            v[1:] == v[:-1] + acc * dt,
            z[1:] == z[:-1] - p.alpha * sigma * dt,
            a >= 0, a <= sigma,
            sigma >= p.thrust_min * cp.exp(-z[:-1]),
            sigma <= cp.multiply(p.thrust_max * np.exp(-z0), 1 - (z[:-1] - z0)),
            h >= 0, h[N] == 0, v[N] == 0]
    prob = cp.Problem(cp.Minimize(dt * cp.sum(sigma)), cons)
    prob.solve(solver="CLARABEL")
    if prob.status != "optimal":
        return np.inf, None
    m = np.exp(z.value)
    m = x0[2] * (1 - (np.log(x0[2]) - z.value))
    return float(x0[2] - m[-1]), np.vstack([h.value, v.value, m])
''',
        "ln m0 written into the caller's x0 (x0[2] = np.log(x0[2]))": '''
import cvxpy as cp
def vertical_socp(x0, t_f, N, params, a_ext=None):
    p = params
    x0 = np.asarray(x0, float)
    m0 = x0[2]
    x0[2] = np.log(m0)                   # the start in log-mass coordinates
    dt = t_f / N
    if a_ext is None:
        a_ext = np.full(N, -p.gravity(x0[0]))
    z0 = np.log(np.maximum(m0 - p.alpha * p.thrust_max * dt * np.arange(N), 1.0))
    h, v, z = cp.Variable(N + 1), cp.Variable(N + 1), cp.Variable(N + 1)
    a, sigma = cp.Variable(N), cp.Variable(N)
    acc = a + a_ext
    cons = [h[0] == x0[0], v[0] == x0[1], z[0] == x0[2],
            h[1:] == h[:-1] + v[:-1] * dt + acc * dt**2 / 2,
            v[1:] == v[:-1] + acc * dt,
            z[1:] == z[:-1] - p.alpha * sigma * dt,
            a >= 0, a <= sigma,
            sigma >= p.thrust_min * cp.exp(-z[:-1]),
            sigma <= cp.multiply(p.thrust_max * np.exp(-z0), 1 - (z[:-1] - z0)),
            h >= 0, h[N] == 0, v[N] == 0]
    prob = cp.Problem(cp.Minimize(dt * cp.sum(sigma)), cons)
    prob.solve(solver="CLARABEL")
    if prob.status not in ("optimal", "optimal_inaccurate"):
        return np.inf, None
    m = np.exp(z.value)
    return float(m0 - m[-1]), np.vstack([h.value, v.value, m])
''',
        "gravity added on top of a given a_ext": '''
import cvxpy as cp
def vertical_socp(x0, t_f, N, params, a_ext=None):
    p = params
    dt = t_f / N
    a_ext = np.zeros(N) if a_ext is None else np.asarray(a_ext, float)
    z0 = np.log(np.maximum(x0[2] - p.alpha * p.thrust_max * dt * np.arange(N), 1.0))
    h, v, z = cp.Variable(N + 1), cp.Variable(N + 1), cp.Variable(N + 1)
    a, sigma = cp.Variable(N), cp.Variable(N)
    acc = a + a_ext - p.gravity(x0[0])
    cons = [h[0] == x0[0], v[0] == x0[1], z[0] == np.log(x0[2]),
            h[1:] == h[:-1] + v[:-1] * dt + acc * dt**2 / 2,
            v[1:] == v[:-1] + acc * dt,
            z[1:] == z[:-1] - p.alpha * sigma * dt,
            a >= 0, a <= sigma,
            sigma >= p.thrust_min * cp.exp(-z[:-1]),
            sigma <= cp.multiply(p.thrust_max * np.exp(-z0), 1 - (z[:-1] - z0)),
            h >= 0, h[N] == 0, v[N] == 0]
    prob = cp.Problem(cp.Minimize(dt * cp.sum(sigma)), cons)
    prob.solve(solver="CLARABEL")
    if prob.status not in ("optimal", "optimal_inaccurate"):
        return np.inf, None
    m = np.exp(z.value)
    return float(x0[2] - m[-1]), np.vstack([h.value, v.value, m])
''',
    },
    "unit07.drag_features": {
        "wrapper of the library's reference": '''
def drag_features(X, k_drag, beta):
    return ke.landing.lift.drag_features(X, k_drag, beta)
''',
        "the mass left out of q (q = k_drag exp(-beta h) |v|)": '''
def drag_features(X, k_drag, beta):
    d = (X.shape[0] - 1) // 2
    h, v = X[d - 1], X[d:2 * d]
    speed = np.sqrt(np.sum(v**2, axis=0))
    q = k_drag * np.exp(-beta * h) * speed
    return np.vstack([np.ones_like(h), q * v, q * speed**2, np.exp(-beta * h)])
''',
        "the altitude taken from row 0 (downrange for the planar lander)": '''
def drag_features(X, k_drag, beta):
    d = (X.shape[0] - 1) // 2
    h, v, zeta = X[0], X[d:2 * d], X[2 * d]
    speed = np.sqrt(np.sum(v**2, axis=0))
    q = k_drag * np.exp(-beta * h - zeta) * speed
    return np.vstack([np.ones_like(h), q * v, q * speed**2, np.exp(-beta * h)])
''',
        "|v| summed instead of the norm": '''
def drag_features(X, k_drag, beta):
    d = (X.shape[0] - 1) // 2
    h, v, zeta = X[d - 1], X[d:2 * d], X[2 * d]
    speed = np.sum(np.abs(v), axis=0)
    q = k_drag * np.exp(-beta * h - zeta) * speed
    return np.vstack([np.ones_like(h), q * v, q * speed**2, np.exp(-beta * h)])
''',
        "np.linalg.norm(v) without axis (one norm over every state)": '''
def drag_features(X, k_drag, beta):
    d = (X.shape[0] - 1) // 2
    h, v, zeta = X[d - 1], X[d:2 * d], X[2 * d]
    speed = np.linalg.norm(v)
    q = k_drag * np.exp(-beta * h - zeta) * speed
    return np.vstack([np.ones_like(h), q * v, q * speed**2, np.exp(-beta * h)])
''',
        "the exponent accumulated in a row of X (the caller's mass row overwritten)": '''
def drag_features(X, k_drag, beta):
    d = (X.shape[0] - 1) // 2
    h, v = X[d - 1], X[d:2 * d]
    speed = np.sqrt(np.sum(v**2, axis=0))
    expo = X[2 * d]
    expo += beta * h                     # beta h + zeta, in place
    q = k_drag * np.exp(-expo) * speed
    return np.vstack([np.ones_like(h), q * v, q * speed**2, np.exp(-beta * h)])
''',
        "the result squeezed (one state gives a 1-D array)": '''
def drag_features(X, k_drag, beta):
    d = (X.shape[0] - 1) // 2
    h, v, zeta = X[d - 1], X[d:2 * d], X[2 * d]
    speed = np.sqrt(np.sum(v**2, axis=0))
    q = k_drag * np.exp(-beta * h - zeta) * speed
    return np.squeeze(np.vstack([np.ones_like(h), q * v, q * speed**2, np.exp(-beta * h)]))
''',
    },
    "unit07.fuel_from_slack": {
        "wrapper of the library's reference": '''
def fuel_from_slack(sigma, dt, m0, isp, g0=9.81):
    return ke.landing.fuel_from_slack(sigma, dt, m0, isp, g0)
''',
        "the linearized fuel m0 dt sum(sigma) / (isp g0)": '''
def fuel_from_slack(sigma, dt, m0, isp, g0=9.81):
    return float(m0 * dt * np.sum(sigma) / (isp * g0))
''',
        "g0 hard-coded as 9.81": '''
def fuel_from_slack(sigma, dt, m0, isp, g0=9.81):
    return float(m0 * (1 - np.exp(-dt * np.sum(sigma) / (isp * 9.81))))
''',
        "sigma scaled in place (sigma *= dt / (isp g0) changes the caller's array)": '''
def fuel_from_slack(sigma, dt, m0, isp, g0=9.81):
    sigma = np.asarray(sigma, float)
    sigma *= dt / (isp * g0)             # each period's drop of ln m
    return float(m0 * (1 - np.exp(-np.sum(sigma))))
''',
        "the mass left, not the fuel burned": '''
def fuel_from_slack(sigma, dt, m0, isp, g0=9.81):
    return float(m0 * np.exp(-dt * np.sum(sigma) / (isp * g0)))
''',
    },
    "unit07.horizon_rule": {
        "wrapper of the library's reference": '''
def horizon_rule(n_start, n_steps):
    return ke.landing.horizon_schedule(n_start, n_steps)
''',
        "float horizons (np.maximum(..., 1.0))": '''
def horizon_rule(n_start, n_steps):
    return np.maximum(n_start - np.arange(n_steps), 1.0)
''',
        "a list of ints, not an array": '''
def horizon_rule(n_start, n_steps):
    return [max(n_start - k, 1) for k in range(n_steps)]
''',
        "off by one (Np_k = n_start - k - 1)": '''
def horizon_rule(n_start, n_steps):
    return np.maximum(n_start - 1 - np.arange(n_steps), 1).astype(int)
''',
        "no floor (the horizon reaches zero and below)": '''
def horizon_rule(n_start, n_steps):
    return (n_start - np.arange(n_steps)).astype(int)
''',
        "an array of a list (float, not int, when n_steps = 0)": '''
def horizon_rule(n_start, n_steps):
    return np.array([max(n_start - k, 1) for k in range(n_steps)])
''',
        "the horizon capped at n_steps": '''
def horizon_rule(n_start, n_steps):
    return np.clip(n_start - np.arange(n_steps), 1, max(n_steps, 1)).astype(int)
''',
    },
}

RIGHT = {
    "unit07.fuel_from_slack": {
        "expm1, the mass kept as a ratio": '''
def fuel_from_slack(sigma, dt, m0, isp, g0=9.81):
    return float(-m0 * np.expm1(-dt * np.sum(sigma) / (isp * g0)))
''',
        "a loop over the periods": '''
import math
def fuel_from_slack(sigma, dt, m0, isp, g0=9.81):
    m = m0
    for s in sigma:
        m *= math.exp(-s * dt / (isp * g0))
    return m0 - m
''',
    },
    "unit07.drag_features": {
        "np.linalg.norm(axis=0) and a loop over the states": '''
def drag_features(X, k_drag, beta):
    X = np.asarray(X, dtype=float)
    d = (X.shape[0] - 1) // 2
    F = np.empty((d + 3, X.shape[1]))
    for j, x in enumerate(X.T):
        h, v, zeta = x[d - 1], x[d:2 * d], x[2 * d]
        speed = np.linalg.norm(v)
        q = k_drag * np.exp(-beta * h - zeta) * speed
        F[:, j] = np.concatenate([[1.0], q * v, [q * speed**2, np.exp(-beta * h)]])
    return F
''',
    },
    "unit07.horizon_rule": {
        "a loop into an int array": '''
def horizon_rule(n_start, n_steps):
    out = np.empty(n_steps, dtype=int)
    for k in range(n_steps):
        out[k] = max(n_start - k, 1)
    return out
''',
        "np.clip with no upper bound": '''
def horizon_rule(n_start, n_steps):
    return np.clip(n_start - np.arange(n_steps), 1, None)
''',
    },
    "unit07.vertical_socp": {
        "the constraints written per period in a loop": '''
import cvxpy as cp
def vertical_socp(x0, t_f, N, params, a_ext=None):
    p = params
    dt = t_f / N
    g = np.full(N, -p.gravity(x0[0])) if a_ext is None else np.asarray(a_ext, float)
    h, v, z = cp.Variable(N + 1), cp.Variable(N + 1), cp.Variable(N + 1)
    a, sigma = cp.Variable(N), cp.Variable(N)
    cons = [h[0] == x0[0], v[0] == x0[1], z[0] == np.log(x0[2]), h[N] == 0, v[N] == 0,
            h >= 0]
    for k in range(N):
        zk = np.log(max(x0[2] - p.alpha * p.thrust_max * dt * k, 1.0))
        acc = a[k] + g[k]
        cons += [h[k + 1] == h[k] + v[k] * dt + acc * dt**2 / 2,
                 v[k + 1] == v[k] + acc * dt,
                 z[k + 1] == z[k] - p.alpha * sigma[k] * dt,
                 a[k] >= 0, a[k] <= sigma[k],
                 sigma[k] >= p.thrust_min * cp.exp(-z[k]),
                 sigma[k] <= p.thrust_max * np.exp(-zk) * (1 - (z[k] - zk))]
    prob = cp.Problem(cp.Minimize(dt * cp.sum(sigma)), cons)
    prob.solve(solver="CLARABEL")
    if prob.status not in ("optimal", "optimal_inaccurate"):
        return np.inf, None
    m = np.exp(z.value)
    return float(x0[2] - m[-1]), np.vstack([h.value, v.value, m])
''',
    },
}
