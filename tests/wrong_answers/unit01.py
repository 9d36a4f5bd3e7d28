"""Typical wrong answers to unit 01's exercises (see ``tests/wrong_answers/__init__.py``)."""

WRONG = {
    "unit01.slow_manifold_koopman": {
        "transposed (columns hold the next values)": '''
def slow_manifold_koopman(lam, mu):
    return np.array([[lam, 0.0, 0.0], [0.0, mu, lam**2 - mu], [0.0, 0.0, lam**2]]).T
''',
        "sign of the coupling term (mu - lam^2)": '''
def slow_manifold_koopman(lam, mu):
    return np.array([[lam, 0.0, 0.0], [0.0, mu, mu - lam**2], [0.0, 0.0, lam**2]])
''',
        "x1^2 advances by lam, not lam^2": '''
def slow_manifold_koopman(lam, mu):
    return np.array([[lam, 0.0, 0.0], [0.0, mu, lam**2 - mu], [0.0, 0.0, lam]])
''',
        "x1^2 advances by |lam|^2 written as lam * abs(lam)": '''
def slow_manifold_koopman(lam, mu):
    lam2 = lam * abs(lam)
    return np.array([[lam, 0.0, 0.0], [0.0, mu, lam2 - mu], [0.0, 0.0, lam2]])
''',
        "wrapper of the library's reference": '''
def slow_manifold_koopman(lam, mu):
    return ke.SlowManifold(lam, mu).koopman_matrix()
''',
    },
    "unit01.edmd_autonomous": {
        "the transposed normal equations (G^-1 V instead of V G^-1)": '''
def edmd_autonomous(X, Y, psi):
    Xl, Yl = psi(X), psi(Y)
    return np.linalg.solve(Xl @ Xl.T, Yl @ Xl.T)
''',
        "X and Y swapped": '''
def edmd_autonomous(X, Y, psi):
    Xl, Yl = psi(Y), psi(X)
    return Yl @ np.linalg.pinv(Xl)
''',
        "fitted on the state, not the lifted state": '''
def edmd_autonomous(X, Y, psi):
    return Y @ np.linalg.pinv(X)
''',
        "cross term without the Gram matrix (Y X^T)": '''
def edmd_autonomous(X, Y, psi):
    Xl, Yl = psi(X), psi(Y)
    return Yl @ Xl.T / Xl.shape[1]
''',
        "scales the lifted data in place (the caller's X and Y change)": '''
def edmd_autonomous(X, Y, psi):
    Xl, Yl = psi(X), psi(Y)
    K = Xl.shape[1]
    Xl /= np.sqrt(K)                  # for conditioning; A is the same
    Yl /= np.sqrt(K)
    return Yl @ np.linalg.pinv(Xl)
''',
        "wrapper of the library's reference": '''
def edmd_autonomous(X, Y, psi):
    Xl, Yl = psi(X), psi(Y)
    N, K = Xl.shape
    data = ke.Snapshots(Xl, Yl, np.zeros((0, K)))
    return ke.edmd(data, ke.IdentityLift(N)).A
''',
    },
    "unit01.eigenfunctions": {
        "right eigenvectors instead of left ones": '''
def eigenfunctions(A, psi, X):
    ev, V = np.linalg.eig(A)
    order = np.argsort(-np.abs(ev))
    return ev[order], V[:, order].T @ psi(X)
''',
        "eigenvector matrix not transposed (W psi instead of W^T psi)": '''
def eigenfunctions(A, psi, X):
    ev, W = np.linalg.eig(A.T)
    order = np.argsort(-np.abs(ev))
    return ev[order], W[:, order] @ psi(X)
''',
        "real parts only": '''
def eigenfunctions(A, psi, X):
    ev, W = np.linalg.eig(A.T)
    order = np.argsort(-np.abs(ev))
    return ev[order].real, W[:, order].real.T @ psi(X)
''',
        "not sorted": '''
def eigenfunctions(A, psi, X):
    ev, W = np.linalg.eig(A.T)
    return ev, W.T @ psi(X)
''',
        "sorted by the real part, not the modulus": '''
def eigenfunctions(A, psi, X):
    ev, W = np.linalg.eig(np.asarray(A).T)
    order = np.argsort(-ev.real)
    return ev[order], W[:, order].T @ psi(X)
''',
        "sorted by decreasing value (np.sort): negative eigenvalues last": '''
def eigenfunctions(A, psi, X):
    ev, W = np.linalg.eig(np.asarray(A).T)
    order = np.argsort(ev)[::-1]
    return ev[order], W[:, order].T @ psi(X)
''',
        "conjugate transpose W^H psi instead of W^T psi": '''
def eigenfunctions(A, psi, X):
    ev, W = np.linalg.eig(np.asarray(A).T)
    order = np.argsort(-np.abs(ev))
    return ev[order], W[:, order].conj().T @ psi(X)
''',
        "scales the caller's A in place (eigenvalues rescaled after)": '''
def eigenfunctions(A, psi, X):
    A = np.asarray(A)
    scale = np.max(np.abs(A))
    A /= scale                        # for conditioning, in place
    ev, W = np.linalg.eig(A.T)
    order = np.argsort(-np.abs(ev))
    return scale * ev[order], W[:, order].T @ psi(X)
''',
        "wrapper of the library's reference": '''
def eigenfunctions(A, psi, X):
    return ke.koopman_eigenfunctions(A, psi, X)
''',
    },
}


RIGHT = {
    "unit01.slow_manifold_koopman": {
        "built entry by entry": '''
def slow_manifold_koopman(lam, mu):
    K = np.zeros((3, 3))
    K[0, 0] = lam
    K[1, 1], K[1, 2] = mu, lam * lam - mu
    K[2, 2] = lam * lam
    return K
''',
    },
    "unit01.edmd_autonomous": {
        "pseudoinverse Y_lift X_lift^+": '''
def slow_manifold_dictionary(X):
    return np.vstack([X[0], X[1], X[0] ** 2])


def edmd_autonomous(X, Y, psi):
    return np.asarray(psi(Y), dtype=float) @ np.linalg.pinv(np.asarray(psi(X), dtype=float))
''',
        "normal equations by solve (G symmetric)": '''
def slow_manifold_dictionary(X):
    return np.vstack([X[0], X[1], X[0] ** 2])


def edmd_autonomous(X, Y, psi):
    Xl, Yl = np.asarray(psi(X), dtype=float), np.asarray(psi(Y), dtype=float)
    return np.linalg.solve(Xl @ Xl.T, Xl @ Yl.T).T
''',
    },
    "unit01.eigenfunctions": {
        "scipy.linalg.eig with left=True, unnormalized": '''
def eigenfunctions(A, psi, X):
    import scipy.linalg
    ev, W = scipy.linalg.eig(np.asarray(A), left=True, right=False)
    order = np.argsort(-np.abs(ev), kind="stable")
    return ev[order], W[:, order].conj().T @ psi(X)
''',
    },
}
