"""Typical wrong answers to unit 00's exercises (see ``tests/wrong_answers/__init__.py``)."""

WRONG = {
    "unit00.rk4_step": {
        "Euler instead of RK4": '''
def rk4_step(f, x, u, dt):
    return x + dt * f(x, u)
''',
        "wrong last stage k4 = f(x + dt k1) (Korda and Mezic's code)": '''
def rk4_step(f, x, u, dt):
    k1 = f(x, u)
    k2 = f(x + 0.5 * dt * k1, u)
    k3 = f(x + 0.5 * dt * k2, u)
    k4 = f(x + dt * k1, u)
    return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
''',
        "equal weights (k1 + k2 + k3 + k4) / 4": '''
def rk4_step(f, x, u, dt):
    k1 = f(x, u)
    k2 = f(x + 0.5 * dt * k1, u)
    k3 = f(x + 0.5 * dt * k2, u)
    k4 = f(x + dt * k3, u)
    return x + dt / 4.0 * (k1 + k2 + k3 + k4)
''',
        "updates x in place (x += ...)": '''
def rk4_step(f, x, u, dt):
    k1 = f(x, u)
    k2 = f(x + 0.5 * dt * k1, u)
    k3 = f(x + 0.5 * dt * k2, u)
    k4 = f(x + dt * k3, u)
    x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x
''',
        "flattens the result (right for one state only)": '''
def rk4_step(f, x, u, dt):
    k1 = f(x, u)
    k2 = f(x + 0.5 * dt * k1, u)
    k3 = f(x + 0.5 * dt * k2, u)
    k4 = f(x + dt * k3, u)
    return np.ravel(x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4))
''',
        "wrapper of the library's reference": '''
def rk4_step(f, x, u, dt):
    return ke.systems.rk4_step(f, x, u, dt)
''',
    },
    "unit00.pendulum_energy": {
        "sign error in the coupling term": '''
def pendulum_energy(x, M, m, l, g):
    x_dot, theta, theta_dot = x[1], x[2], x[3]
    kinetic = (0.5 * (M + m) * x_dot**2 - m * l * np.cos(theta) * x_dot * theta_dot
               + 0.5 * m * l**2 * theta_dot**2)
    return kinetic + m * g * l * np.cos(theta)
''',
        "cart mass only in the translational term": '''
def pendulum_energy(x, M, m, l, g):
    x_dot, theta, theta_dot = x[1], x[2], x[3]
    kinetic = (0.5 * M * x_dot**2 + m * l * np.cos(theta) * x_dot * theta_dot
               + 0.5 * m * l**2 * theta_dot**2)
    return kinetic + m * g * l * np.cos(theta)
''',
        "potential with sin instead of cos": '''
def pendulum_energy(x, M, m, l, g):
    x_dot, theta, theta_dot = x[1], x[2], x[3]
    kinetic = (0.5 * (M + m) * x_dot**2 + m * l * np.cos(theta) * x_dot * theta_dot
               + 0.5 * m * l**2 * theta_dot**2)
    return kinetic + m * g * l * np.sin(theta)
''',
        "gravity hard-coded as 9.81": '''
def pendulum_energy(x, M, m, l, g):
    x_dot, theta, theta_dot = x[1], x[2], x[3]
    kinetic = (0.5 * (M + m) * x_dot**2 + m * l * np.cos(theta) * x_dot * theta_dot
               + 0.5 * m * l**2 * theta_dot**2)
    return kinetic + m * 9.81 * l * np.cos(theta)
''',
        "wraps theta into [-pi, pi) in place (the caller's x changes)": '''
def pendulum_energy(x, M, m, l, g):
    x[2] = (x[2] + np.pi) % (2 * np.pi) - np.pi
    x_dot, theta, theta_dot = x[1], x[2], x[3]
    kinetic = (0.5 * (M + m) * x_dot**2 + m * l * np.cos(theta) * x_dot * theta_dot
               + 0.5 * m * l**2 * theta_dot**2)
    return kinetic + m * g * l * np.cos(theta)
''',
        "states indexed as rows (x.T): right for one state only": '''
def pendulum_energy(x, M, m, l, g):
    x_dot, theta, theta_dot = x.T[1], x.T[2], x.T[3]
    kinetic = (0.5 * (M + m) * x_dot**2 + m * l * np.cos(theta) * x_dot * theta_dot
               + 0.5 * m * l**2 * theta_dot**2)
    return kinetic + m * g * l * np.cos(theta)
''',
        "wrapper of the library's reference": '''
def pendulum_energy(x, M, m, l, g):
    return ke.CartPendulum(ke.PendulumParams(M=M, m=m, l=l, g=g)).energy(x)
''',
    },
}


RIGHT = {
    "unit00.rk4_step": {
        "stages in a loop with Butcher weights": '''
def rk4_step(f, x, u, dt):
    c, w = (0.0, 0.5, 0.5, 1.0), (1.0, 2.0, 2.0, 1.0)
    ks, k = [], None
    for ci in c:
        k = f(x if k is None else x + ci * dt * k, u)
        ks.append(k)
    return x + dt / 6.0 * sum(wi * ki for wi, ki in zip(w, ks))
''',
        "Butcher tableau as arrays": '''
def rk4_step(f, x, u, dt):
    a = np.array([[0, 0, 0], [0.5, 0, 0], [0, 0.5, 0], [0, 0, 1.0]])
    b = np.array([1.0, 2.0, 2.0, 1.0]) / 6.0
    ks = []
    for i in range(4):
        xi = x + dt * sum(a[i, j] * ks[j] for j in range(i)) if i else x
        ks.append(f(xi, u))
    return x + dt * sum(bi * ki for bi, ki in zip(b, ks))
''',
    },
    "unit00.pendulum_energy": {
        "from the bob's velocity components": '''
def pendulum_energy(x, M, m, l, g):
    x_dot, theta, theta_dot = x[1], x[2], x[3]
    vx = x_dot + l * np.cos(theta) * theta_dot        # d/dt (x + l sin theta)
    vy = -l * np.sin(theta) * theta_dot               # d/dt (l cos theta)
    return 0.5 * M * x_dot**2 + 0.5 * m * (vx**2 + vy**2) + m * g * l * np.cos(theta)
''',
    },
}
