"""The DMD family of koopedu beside PyDMD's: the noise bias of plain,
forward-backward and total-least-squares DMD, the optimal and energy ranks, and DMD with
control.

Run:  python benchmarks/dmd_family.py      (a few seconds; writes benchmarks/results/dmd_family.md)

PyDMD (``pip install pydmd``) is optional: without it only koopedu's columns are filled.
It is no dependency of koopedu or of its tests.

1. Bias. PyDMD's own test system (tests/test_dmd.py): x+ = A x, A = [[1, 1], [-1, 2]] /
   sqrt(3), eigenvalues exp(+-i pi / 6) on the unit circle, 100 snapshots from [0.5, 1],
   white measurement noise of standard deviation sigma on every entry, seeds 0-19
   (numpy's default_rng). Mean over seeds and eigenvalues of |lambda| - 1 for exact DMD,
   ``debias="fb"`` and ``debias="tls"``, against PyDMD's ``DMD(svd_rank=-1)``,
   ``FbDMD(svd_rank=-1)`` and ``DMD(svd_rank=-1, tlsq_rank=2)``, and the largest distance
   between the two libraries' eigenvalues over the seeds.
2. Ranks. The field of PyDMD's tests/test_datasets/input_sample.npy, sech(x + 3) e^(2.3 i t)
   + 2 sech(x) tanh(x) e^(2.8 i t), on our own grid (400 points in [-5, 5], 15 snapshots in
   [0, 4 pi]) plus complex white noise: ``rank="optimal"`` against PyDMD's ``svd_rank=0``,
   ``rank=0.9`` and ``0.99`` against ``svd_rank=0.9`` and ``0.99``.
3. DMD with control. A random stable 6-state, 2-input system, 60 snapshots: the largest
   distance between koopedu's and PyDMD's ``DMDc(svd_rank=-1)`` eigenvalues and B, and
   koopedu's errors in A and B.
4. Forward-backward on noise-free pairs whose X and Y have different POD bases (x+ = A x,
   A = [[0.5, -0.8], [0.9, 0.3]], 50 random states of standard deviations 3 and 0.3):
   koopedu projects the forward and the backward map on X's POD modes, as Dawson et al.
   (2016) do, and is exact; PyDMD 2025.8's FbDMD forms the backward map in Y's POD
   coordinates and multiplies it with the forward one in X's, which agree only when the
   two bases nearly coincide (as on the test_dmd trajectory, where the two fb estimates
   differ by 2e-5 to 7e-5).
5. Forward-backward on a fast oscillator: x+ = R(2.5) x (a rotation by 2.5 rad per step,
   eigenvalues e^(+-2.5i) with negative real part), otherwise as in 1 at sigma = 0.05:
   the mean bias of |lambda| - 1 and the largest angle error over the seeds. koopedu takes
   each eigenvalue's square root on the branch of the forward estimate; the principal
   matrix root (scipy.linalg.sqrtm, PyDMD's FbDMD) returns -lambda = e^(-+0.64i), each
   angle off by pi (1.9 rad between the sorted angles, the table's measure).
"""

from __future__ import annotations

import importlib.metadata
import os
import platform
import warnings
from pathlib import Path

import numpy as np

import koopedu as ke

warnings.filterwarnings("ignore", module="pydmd")   # its condition-number notes
try:
    import pydmd
except ImportError:                  # optional: the comparison columns stay empty
    pydmd = None

A_TEST = np.array([[1.0, 1.0], [-1.0, 2.0]]) / np.sqrt(3)
SIGMAS = (0.01, 0.05)
SEEDS = range(20)


def test_dmd_snapshots(seed: int, sigma: float) -> np.ndarray:
    """PyDMD's test_dmd system with white measurement noise, (2, 100)."""
    X = np.zeros((2, 100))
    X[:, 0] = [0.5, 1.0]
    for k in range(1, 100):
        X[:, k] = A_TEST @ X[:, k - 1]
    return X + sigma * np.random.default_rng(seed).normal(size=X.shape)


def _distance(a, b) -> float:
    """Largest distance from an eigenvalue of either set to the nearest of the other."""
    a, b = np.asarray(a), np.asarray(b)
    return float(max(max(np.min(np.abs(b - x)) for x in a), max(np.min(np.abs(a - x)) for x in b)))


def bias_rows() -> list[str]:
    variants = [("exact DMD", None, lambda: pydmd.DMD(svd_rank=-1)),
                ("forward-backward", "fb", lambda: pydmd.FbDMD(svd_rank=-1)),
                ("total least squares", "tls", lambda: pydmd.DMD(svd_rank=-1, tlsq_rank=2))]
    rows = []
    for sigma in SIGMAS:
        for label, debias, make in variants:
            ours, theirs, gap = [], [], 0.0
            for seed in SEEDS:
                D = test_dmd_snapshots(seed, sigma)
                lam = ke.dmd(D[:, :-1], D[:, 1:], debias=debias).eigvals
                ours.append(np.mean(np.abs(lam) - 1))
                if pydmd is not None:
                    mu = make().fit(D).eigs
                    theirs.append(np.mean(np.abs(mu) - 1))
                    gap = max(gap, _distance(lam, mu))
            py = f"{np.mean(theirs):.2e}" if theirs else "-"
            agree = f"{gap:.1e}" if theirs else "-"
            rows.append(f"| {sigma:.2f} | {label} | {np.mean(ours):.2e} | {py} | {agree} |")
    return rows


def sample_field(sigma: float, seed: int = 0) -> np.ndarray:
    x = np.linspace(-5, 5, 400)[:, None]
    t = np.linspace(0, 4 * np.pi, 15)[None, :]
    F = (1 / np.cosh(x + 3)) * np.exp(2.3j * t) + 2 * (np.tanh(x) / np.cosh(x)) * np.exp(2.8j * t)
    rng = np.random.default_rng(seed)
    return F + sigma * (rng.normal(size=F.shape) + 1j * rng.normal(size=F.shape)) / np.sqrt(2)


def rank_rows() -> list[str]:
    rows = []
    for sigma in (0.0, 0.01, 0.1, 0.5):
        D = sample_field(sigma)
        for ours, theirs in (("optimal", 0), (0.9, 0.9), (0.99, 0.99)):
            if sigma == 0.0 and ours == "optimal":
                continue                 # no noise: the threshold sees only rounding
            res = ke.dmd(D[:, :-1], D[:, 1:], rank=ours)
            py, gap = "-", "-"
            if pydmd is not None:
                other = pydmd.DMD(svd_rank=theirs).fit(D)
                py = str(len(other.eigs))
                if len(other.eigs) == res.rank:
                    gap = f"{_distance(res.eigvals, other.eigs):.1e}"
            rows.append(f"| {sigma:.2f} | {ours!r} | {res.rank} | {py} | {gap} |")
    return rows


def dmdc_rows() -> list[str]:
    rng = np.random.default_rng(0)
    n, m, K = 6, 2, 60
    Q = np.linalg.qr(rng.normal(size=(n, n)))[0]
    A = Q @ np.diag(rng.uniform(0.3, 0.95, n)) @ Q.T
    B = rng.normal(size=(n, m))
    U = rng.normal(size=(m, K))
    S = np.zeros((n, K + 1))
    S[:, 0] = rng.normal(size=n)
    for k in range(K):
        S[:, k + 1] = A @ S[:, k] + B @ U[:, k]
    fit = ke.dmdc(S[:, :-1], S[:, 1:], U)
    row = (f"| {np.max(np.abs(fit.A - A)):.1e} | {np.max(np.abs(fit.B - B)):.1e} | "
           f"{_distance(fit.dmd.eigvals, np.linalg.eigvals(A)):.1e} |")
    if pydmd is None:
        return [row + " - | - |"]
    other = pydmd.DMDc(svd_rank=-1).fit(S, U)
    return [row + f" {_distance(fit.dmd.eigvals, other.eigs):.1e} | "
                  f"{np.max(np.abs(fit.B - other.B)):.1e} |"]


def fb_basis_row() -> str:
    rng = np.random.default_rng(0)
    A = np.array([[0.5, -0.8], [0.9, 0.3]])
    X = np.diag([3.0, 0.3]) @ rng.normal(size=(2, 50))
    truth = np.linalg.eigvals(A)
    ours = _distance(ke.dmd(X, A @ X, debias="fb").eigvals, truth)
    theirs = "-"
    if pydmd is not None:
        theirs = f"{_distance(pydmd.FbDMD(svd_rank=-1).fit(X, A @ X).eigs, truth):.1e}"
    return f"| {ours:.1e} | {theirs} |"


def fast_oscillator_rows() -> list[str]:
    th = 2.5
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    X = np.zeros((2, 100))
    X[:, 0] = [0.5, 1.0]
    for k in range(1, 100):
        X[:, k] = R @ X[:, k - 1]
    fits = {"koopedu exact DMD": lambda D: ke.dmd(D[:, :-1], D[:, 1:]).eigvals,
            "koopedu fb": lambda D: ke.dmd(D[:, :-1], D[:, 1:], debias="fb").eigvals,
            "koopedu tls": lambda D: ke.dmd(D[:, :-1], D[:, 1:], debias="tls").eigvals}
    if pydmd is not None:
        fits["PyDMD FbDMD"] = lambda D: pydmd.FbDMD(svd_rank=-1).fit(D).eigs
    rows = []
    for label, fit in fits.items():
        bias, angle = [], 0.0
        for seed in SEEDS:
            lam = fit(X + 0.05 * np.random.default_rng(seed).normal(size=X.shape))
            bias.append(np.mean(np.abs(lam) - 1))
            angle = max(angle, float(np.max(np.abs(np.sort(np.angle(lam)) - [-th, th]))))
        rows.append(f"| {label} | {np.mean(bias):.2e} | {angle:.1e} |")
    return rows


def main() -> str:
    version = importlib.metadata.version("pydmd") if pydmd is not None else "not installed"
    lines = [
        "# The DMD family beside PyDMD",
        "",
        f"`python benchmarks/dmd_family.py` on {platform.machine()}, {os.cpu_count()} cores, "
        f"numpy {np.__version__}, PyDMD {version}.",
        "",
        "## Noise bias of |lambda| - 1 (PyDMD's test_dmd system, 20 seeds)",
        "",
        "| sigma | method | koopedu | PyDMD | max eigenvalue distance |",
        "|---|---|---|---|---|",
        *bias_rows(),
        "",
        "## Ranks (PyDMD's input_sample field plus noise; PyDMD's svd_rank=0 is the optimal "
        "threshold)",
        "",
        "| noise sigma | rank | koopedu rank | PyDMD rank | max eigenvalue distance |",
        "|---|---|---|---|---|",
        *rank_rows(),
        "",
        "## DMD with control (6 states, 2 inputs, 60 snapshots, no noise)",
        "",
        "| max error A | max error B | eigenvalues vs eig(A) | eigenvalues vs PyDMD | B vs PyDMD |",
        "|---|---|---|---|---|",
        *dmdc_rows(),
        "",
        "## Forward-backward DMD on noise-free pairs with different POD bases of X and Y",
        "",
        "| koopedu: eigenvalue error | PyDMD FbDMD: eigenvalue error |",
        "|---|---|",
        fb_basis_row(),
        "",
        "## A fast oscillator (2.5 rad per step), sigma = 0.05, 20 seeds",
        "",
        "| method | mean of abs(lambda) - 1 | largest angle error (rad) |",
        "|---|---|---|",
        *fast_oscillator_rows(),
        "",
    ]
    text = "\n".join(lines)
    out = Path(__file__).parent / "results" / "dmd_family.md"
    out.write_text(text, encoding="utf-8")
    return text


if __name__ == "__main__":
    print(main())
