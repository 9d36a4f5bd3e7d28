"""Typical wrong answers to unit 02's exercises (see ``tests/wrong_answers/__init__.py``)."""

_FIT = '''
def edmd_fit(X, U, Y, lift, ridge=0.0):
    X_lift, Y_lift = lift(X), lift(Y)
    N, K = X_lift.shape
    W = np.vstack([X_lift, U])
    G = W @ W.T / K + ridge * np.eye(W.shape[0])
    V = Y_lift @ W.T / K
    M = np.linalg.solve(G, V.T).T
    A, B = M[:, :N], M[:, N:]
    C = lift.state_matrix()
    if C is None:
        C = np.linalg.lstsq(X_lift.T, X.T, rcond=None)[0].T
    return A, B, C
'''


def _fit(old: str, new: str) -> str:
    assert old in _FIT, old
    return _FIT.replace(old, new)


_RUN = '''
def free_run(A, B, C, lift, x0, U):
    z = np.asarray(lift(x0), dtype=float)
    T = U.shape[1]
    X_hat = np.empty((C.shape[0], T + 1))
    X_hat[:, 0] = C @ z
    for k in range(T):
        z = A @ z + B @ U[:, k]
        X_hat[:, k + 1] = C @ z
    return X_hat
'''


def _run(old: str, new: str) -> str:
    assert old in _RUN, old
    return _RUN.replace(old, new)


WRONG = {
    "unit02.edmd_fit": {
        "the transposed normal equations (G^-1 V^T instead of (G^-1 V^T)^T)":
            _fit("M = np.linalg.solve(G, V.T).T", "M = np.linalg.solve(G, V.T)[:V.shape[0]]"),
        "missing ridge": _fit("G = W @ W.T / K + ridge * np.eye(W.shape[0])", "G = W @ W.T / K"),
        "ridge on the unnormalized Gram matrix":
            _fit("G = W @ W.T / K + ridge * np.eye(W.shape[0])\n    V = Y_lift @ W.T / K",
                 "G = W @ W.T + ridge * np.eye(W.shape[0])\n    V = Y_lift @ W.T"),
        "C = [I 0] even when the state is not in the lift":
            _fit("C = lift.state_matrix()\n    if C is None:\n        C = np.linalg.lstsq(X_lift.T, X.T, rcond=None)[0].T",
                 "C = np.eye(X.shape[0], N)"),
        "C fitted on the successors (2.36 with Y)":
            _fit("C = lift.state_matrix()\n    if C is None:\n        C = np.linalg.lstsq(X_lift.T, X.T, rcond=None)[0].T",
                 "C = np.linalg.lstsq(Y_lift.T, X.T, rcond=None)[0].T"),
        "A and B swapped blocks": _fit("A, B = M[:, :N], M[:, N:]",
                                       "m = U.shape[0]\n    B, A = M[:, :m], M[:, m:]"),
        "X and Y swapped": _fit("X_lift, Y_lift = lift(X), lift(Y)", "X_lift, Y_lift = lift(Y), lift(X)"),
        # a ridge of the wrong form, invisible at ridge 0 and at a tiny ridge
        "ridge on the lifted states' rows only (not on the inputs')":
            _fit("G = W @ W.T / K + ridge * np.eye(W.shape[0])",
                 "G = W @ W.T / K + ridge * np.diag([1.0] * N + [0.0] * U.shape[0])"),
        "Gram matrix divided by K - 1 (a sample covariance)":
            _fit("G = W @ W.T / K + ridge * np.eye(W.shape[0])\n    V = Y_lift @ W.T / K",
                 "G = W @ W.T / (K - 1) + ridge * np.eye(W.shape[0])\n    V = Y_lift @ W.T / (K - 1)"),
        # the edge m = 0: M[:, -0:] is all of M
        "B = M[:, -m:] (all of M when there are no inputs)":
            _fit("A, B = M[:, :N], M[:, N:]", "A, B = M[:, :N], M[:, -U.shape[0]:]"),
        # the caller's input overwritten (the values are right)
        "U scaled in place by 1/sqrt(K) (the fit is right, the caller's U is not)":
            _fit("W = np.vstack([X_lift, U])\n    G = W @ W.T / K + ridge * np.eye(W.shape[0])\n"
                 "    V = Y_lift @ W.T / K",
                 "U /= np.sqrt(K)\n    X_lift, Y_lift = X_lift / np.sqrt(K), Y_lift / np.sqrt(K)\n"
                 "    W = np.vstack([X_lift, U])\n    G = W @ W.T + ridge * np.eye(W.shape[0])\n"
                 "    V = Y_lift @ W.T\n    X_lift = X_lift * np.sqrt(K)"),
        # a wrong shape invisible with one input
        "only the first input's column of B (right for m = 1)":
            _fit("A, B = M[:, :N], M[:, N:]", "A, B = M[:, :N], M[:, N:N + 1]"),
        "wrapper of the library's reference": '''
def edmd_fit(X, U, Y, lift, ridge=0.0):
    model = ke.edmd(ke.Snapshots(X, Y, U), lift, ridge=ridge)
    return model.A, model.B, model.C
''',
    },
    "unit02.free_run": {
        "off-by-one horizon (x0 left out)": '''
def free_run(A, B, C, lift, x0, U):
    z = np.asarray(lift(x0), dtype=float)
    out = []
    for k in range(U.shape[1]):
        z = A @ z + B @ U[:, k]
        out.append(C @ z)
    return np.column_stack(out)
''',
        "input applied one step late": _run("z = A @ z + B @ U[:, k]",
                                            "z = A @ z + (B @ U[:, k - 1] if k > 0 else 0.0)"),
        "re-lifting the predicted state every step": _run("z = A @ z + B @ U[:, k]",
                                                          "z = A @ z + B @ U[:, k]\n        z = lift(C @ z)"),
        "input term left out": _run("z = A @ z + B @ U[:, k]", "z = A @ z"),
        "only the first input (B[:, 0] u_0: right for one input only)": _run(
            "z = A @ z + B @ U[:, k]", "z = A @ z + B[:, 0] * U[0, k]"),
        "the lifted state updated in place (overwrites x0 when lift returns it)": _run(
            "z = A @ z + B @ U[:, k]", "z[:] = A @ z + B @ U[:, k]"),
        # the specified dtype: X_hat is float whatever x0 is
        "X_hat allocated like x0 (an integer x0 truncates the run)": _run(
            "X_hat = np.empty((C.shape[0], T + 1))",
            "X_hat = np.empty((C.shape[0], T + 1), dtype=np.asarray(x0).dtype)"),
        "wrapper of the library's reference": '''
def free_run(A, B, C, lift, x0, U):
    return ke.KoopmanPredictor(A, B, C, lift).simulate(x0, U)
''',
    },
    "unit02.rrmse": {
        "fraction, not percent": '''
def rrmse(pred, true):
    return np.sqrt(np.sum((pred - true) ** 2)) / np.sqrt(np.sum(true ** 2))
''',
        "per-state errors averaged": '''
def rrmse(pred, true):
    return 100.0 * np.mean(np.sqrt(np.sum((pred - true) ** 2, axis=1))
                           / np.sqrt(np.sum(true ** 2, axis=1)))
''',
        "no square roots": '''
def rrmse(pred, true):
    return 100.0 * np.sum((pred - true) ** 2) / np.sum(true ** 2)
''',
        "the prediction overwritten in place (pred -= true)": '''
def rrmse(pred, true):
    pred -= true
    return 100.0 * np.sqrt(np.sum(pred ** 2)) / np.sqrt(np.sum(true ** 2))
''',
        "summed over time only (an array with one entry per state)": '''
def rrmse(pred, true):
    return 100.0 * np.sqrt(np.sum((pred - true) ** 2, axis=1)) / np.sqrt(np.sum(true ** 2))
''',
        # a wrong norm invisible with a single state (one row)
        "matrix 2-norm (the largest singular value: right for one state only)": '''
def rrmse(pred, true):
    return 100.0 * np.linalg.norm(pred - true, 2) / np.linalg.norm(true, 2)
''',
        "wrapper of the library's reference": '''
def rrmse(pred, true):
    return ke.rrmse(pred, true)
''',
    },
}


RIGHT = {
    "unit02.edmd_fit": {
        "lstsq on the ridge-augmented data (no Gram matrix)": '''
def edmd_fit(X, U, Y, lift, ridge=0.0):
    X_lift, Y_lift = lift(X), lift(Y)
    N, K = X_lift.shape
    W = np.vstack([X_lift, U])
    # min ||Y_lift - M W||^2 / K + ridge ||M||^2 is [A B] G = V with G = W W^T / K + ridge I
    W_aug = np.hstack([W, np.sqrt(ridge * K) * np.eye(W.shape[0])])
    Y_aug = np.hstack([Y_lift, np.zeros((N, W.shape[0]))])
    M = np.linalg.lstsq(W_aug.T, Y_aug.T, rcond=None)[0].T
    C = lift.state_matrix()
    if C is None:
        C = X @ np.linalg.pinv(X_lift)
    return M[:, :N], M[:, N:], C
''',
        "pinv of G, and C by the pseudoinverse": '''
def edmd_fit(X, U, Y, lift, ridge=0.0):
    X_lift, Y_lift = lift(X), lift(Y)
    N, K = X_lift.shape
    W = np.vstack([X_lift, U])
    G = W @ W.T / K + ridge * np.eye(W.shape[0])
    M = (Y_lift @ W.T / K) @ np.linalg.pinv(G, hermitian=True)
    C = lift.state_matrix()
    if C is None:
        C = X @ np.linalg.pinv(X_lift)
    return M[:, :N], M[:, N:], C
''',
        "Cholesky factorization (scipy.linalg.cho_solve)": '''
def edmd_fit(X, U, Y, lift, ridge=0.0):
    import scipy.linalg as sla
    X_lift, Y_lift = lift(X), lift(Y)
    N, K = X_lift.shape
    W = np.vstack([X_lift, U])
    G = W @ W.T / K + ridge * np.eye(W.shape[0])
    M = sla.cho_solve(sla.cho_factor(G), (Y_lift @ W.T / K).T).T
    C = lift.state_matrix()
    if C is None:
        C = np.linalg.lstsq(X_lift.T, X.T, rcond=None)[0].T
    return M[:, :N], M[:, N:], C
''',
    },
    "unit02.free_run": {
        "lifted states collected, read out with C once": '''
def free_run(A, B, C, lift, x0, U):
    zs = [np.asarray(lift(x0), dtype=float)]
    for k in range(U.shape[1]):
        zs.append(A @ zs[-1] + B @ U[:, k])
    return C @ np.column_stack(zs)
''',
    },
    "unit02.rrmse": {
        "Frobenius norms (np.linalg.norm)": '''
def rrmse(pred, true):
    return float(100.0 * np.linalg.norm(pred - true) / np.linalg.norm(true))
''',
        "a loop over the states": '''
def rrmse(pred, true):
    err = tot = 0.0
    for p, t in zip(pred, true):
        err += np.sum((p - t) ** 2)
        tot += np.sum(t ** 2)
    return 100.0 * np.sqrt(err / tot)
''',
    },
}
