"""Speed of the foundation: data collection and EDMD on the thesis experiment.

Runs a baseline and the candidate in one process and prints the ratio:

- ``collect`` (all 20 trajectories stepped at once) vs a loop over trajectories;
- ``edmd`` by the normal equations (2.37)-(2.38) vs the pseudoinverse of the K-column
  data matrix (2.35), on 20 x 1000 samples with 100 RBFs (N = 104).

Usage: ``python benchmarks/foundation.py`` (writes ``benchmarks/results/foundation.md``).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

import koopedu as ke


def best_of(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> str:
    pend, dt = ke.CartPendulum(), 0.01
    x0 = np.array([0.0, 0.0, np.pi, 0.0])
    Us = ke.signals.sinusoids(20, 1000, dt, seed=0)

    t_collect, data = best_of(lambda: ke.collect(pend, x0, Us, dt))
    t_loop, _ = best_of(lambda: [pend.simulate(x0, Us[:, k], dt) for k in range(20)], repeat=3)

    lift = ke.RBFLift(ke.select_centers(data.X, 100, seed=1), "inverse_quadratic")
    t_lift, _ = best_of(lambda: (lift(data.X), lift(data.Y)))
    t_edmd, model = best_of(lambda: ke.edmd(data, lift, ridge=1e-8))

    def pinv_fit():
        Z, Zp = lift(data.X), lift(data.Y)
        return Zp @ np.linalg.pinv(np.vstack([Z, data.U]))

    t_pinv, AB = best_of(pinv_fit, repeat=3)
    # The inverse-quadratic Gram matrix is ill-conditioned, so the two [A B] differ entry by
    # entry; what matters is how well each fits the data: the relative residual of Z+.
    Z, Zp = lift(data.X), lift(data.Y)
    W = np.vstack([Z, data.U])
    res = lambda M: np.linalg.norm(Zp - M @ W) / np.linalg.norm(Zp)  # noqa: E731
    res_ne, res_pinv = res(np.hstack([model.A, model.B])), res(AB)

    rows = [
        ("collect 20 x 1000 steps (vectorized)", t_collect, t_loop, "loop over trajectories"),
        ("edmd, 100 RBFs, 2e4 samples (normal equations)", t_edmd, t_pinv, "pseudoinverse (2.35)"),
    ]
    lines = ["| task | time (s) | baseline | baseline time (s) | speed-up |",
             "|---|---|---|---|---|"]
    for name, t, tb, base in rows:
        lines.append(f"| {name} | {t:.4f} | {base} | {tb:.4f} | {tb / t:.1f}x |")
    lines.append("")
    lines.append(f"Lifting X and Y alone: {t_lift:.4f} s. Relative residual of Z+ (the fit "
                 f"quality): normal equations with ridge 1e-8 {res_ne:.2e}, pseudoinverse "
                 f"{res_pinv:.2e}; cond(G) = {model.info['cond_G']:.1e}.")
    text = "\n".join(lines)
    print(text)
    out = Path(__file__).parent / "results" / "foundation.md"
    out.parent.mkdir(exist_ok=True)
    out.write_text("# Foundation benchmark\n\n" + text + "\n")
    return text


if __name__ == "__main__":
    main()
