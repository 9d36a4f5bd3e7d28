"""Typical wrong answers to unit 03's exercises (see ``tests/wrong_answers/__init__.py``)."""

WRAPPER = "wrapper of the library's reference"

WRONG = {
    "unit03.rbf_polyharmonic": {
        "log(r2) instead of log(sqrt(r2))": '''
def rbf_polyharmonic(r2, k):
    r2 = np.asarray(r2, dtype=float)
    return r2 ** (k / 2) * np.log(r2, out=np.zeros_like(r2), where=r2 > 0)
''',
        "np.where still evaluates log(0)": '''
def rbf_polyharmonic(r2, k):
    r2 = np.asarray(r2, dtype=float)
    return np.where(r2 > 0, r2 ** (k / 2) * 0.5 * np.log(r2), 0.0)
''',
        "exponent k instead of k/2": '''
def rbf_polyharmonic(r2, k):
    r2 = np.asarray(r2, dtype=float)
    return r2 ** k * 0.5 * np.log(r2, out=np.zeros_like(r2), where=r2 > 0)
''',
        WRAPPER: '''
def rbf_polyharmonic(r2, k):
    return ke.RBF_TABLE["polyharmonic"](r2, 1.0, k)
''',
    },
    "unit03.rbf_lift": {
        "state not prepended": '''
def rbf_lift(X, centers, eps):
    r2 = np.sum((X[:, None, :] - centers[:, :, None]) ** 2, axis=0)
    return 1.0 / (1.0 + eps**2 * r2)
''',
        "eps instead of eps squared": '''
def rbf_lift(X, centers, eps):
    r2 = np.sum((X[:, None, :] - centers[:, :, None]) ** 2, axis=0)
    return np.vstack([X, 1.0 / (1.0 + eps * r2)])
''',
        "distance instead of squared distance": '''
def rbf_lift(X, centers, eps):
    r = np.sqrt(np.sum((X[:, None, :] - centers[:, :, None]) ** 2, axis=0))
    return np.vstack([X, 1.0 / (1.0 + eps**2 * r)])
''',
        "a Python loop over samples": '''
def rbf_lift(X, centers, eps):
    Z = np.empty((X.shape[0] + centers.shape[1], X.shape[1]))
    for k in range(X.shape[1]):
        Z[:X.shape[0], k] = X[:, k]
        for j in range(centers.shape[1]):
            Z[X.shape[0] + j, k] = 1.0 / (1.0 + eps**2 * np.sum((X[:, k] - centers[:, j])**2))
    return Z
''',
        WRAPPER: '''
def rbf_lift(X, centers, eps):
    return ke.RBFLift(centers, "inverse_quadratic", eps=eps)(X)
''',
    },
    "unit03.koopman_fit": {
        "the transposed normal equations": '''
def koopman_fit(Zx, Zy, U, ridge):
    W = np.vstack([Zx, U]); K = W.shape[1]
    G = W @ W.T / K + ridge * np.eye(W.shape[0])
    V = Zy @ W.T / K
    M = np.linalg.solve(G, V.T)
    N = Zx.shape[0]
    return M[:N], M[N:]
''',
        "missing ridge": '''
def koopman_fit(Zx, Zy, U, ridge):
    W = np.vstack([Zx, U]); K = W.shape[1]
    G = W @ W.T / K
    V = Zy @ W.T / K
    M = np.linalg.solve(G, V.T).T
    N = Zx.shape[0]
    return M[:, :N], M[:, N:]
''',
        "ridge on the unnormalized Gram matrix": '''
def koopman_fit(Zx, Zy, U, ridge):
    W = np.vstack([Zx, U])
    G = W @ W.T + ridge * np.eye(W.shape[0])
    V = Zy @ W.T
    M = np.linalg.solve(G, V.T).T
    N = Zx.shape[0]
    return M[:, :N], M[:, N:]
''',
        WRAPPER: '''
def koopman_fit(Zx, Zy, U, ridge):
    m = ke.edmd(ke.Snapshots(Zx, Zy, U), ke.IdentityLift(Zx.shape[0]), ridge)
    return m.A, m.B
''',
    },
    "unit03.conserved_momentum": {
        "momentum without the friction term mu x": '''
def conserved_momentum(X, params):
    p = params
    return (p.M + p.m) * X[1] + p.m * p.l * np.cos(X[2]) * X[3]
''',
        "cart mass M instead of M + m": '''
def conserved_momentum(X, params):
    p = params
    return p.mu * X[0] + p.M * X[1] + p.m * p.l * np.cos(X[2]) * X[3]
''',
        "the sign of the bob's term": '''
def conserved_momentum(X, params):
    p = params
    return p.mu * X[0] + (p.M + p.m) * X[1] - p.m * p.l * np.cos(X[2]) * X[3]
''',
        "the cart position alone (x stays where it is)": '''
def conserved_momentum(X, params):
    return np.asarray(X, dtype=float)[0]
''',
        WRAPPER: '''
def conserved_momentum(X, params):
    return ke.CartPendulum(params).conserved_momentum(X)
''',
    },
    "unit03.trig_features": {
        "sin and cos interleaved per angle": '''
def trig_features(X, angles):
    A = np.asarray(X, dtype=float)[list(angles)]
    return np.stack([np.sin(A), np.cos(A)], axis=1).reshape(2 * len(angles), -1)
''',
        "cos first, then sin": '''
def trig_features(X, angles):
    A = np.asarray(X, dtype=float)[list(angles)]
    return np.vstack([np.cos(A), np.sin(A)])
''',
        "the raw angle kept beside the sine": '''
def trig_features(X, angles):
    A = np.asarray(X, dtype=float)[list(angles)]
    return np.vstack([np.sin(A), A])
''',
        WRAPPER: '''
def trig_features(X, angles):
    return ke.TrigLift(np.shape(X)[0], angles, include_state=False)(X)
''',
    },
}
