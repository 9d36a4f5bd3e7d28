"""Linear against bilinear Koopman predictors and controllers on the cart-pendulum (issue 17
item 3): the same lift, the same data, z+ = A z + B u (``ke.edmd``) against
z+ = A z + B u + u H z (``ke.edmd(..., bilinear=True)``), KoopmanMPC against BilinearMPC
(one QP per step, linearized along the shifted previous plan).

Run:  python benchmarks/bilinear.py                 (several minutes on 2 idle cores)
      python benchmarks/bilinear.py --quick         (one seed, short runs: a smoke test)

Setting (the course's, units 03-06): ``koopedu.course.experiments.pendulum_data(seed)``,
20 trajectories of 1000 steps at dt = 0.01 s from the hanging rest state under random
sinusoids (|u| < 1); the lift is the state plus 100 inverse-quadratic RBFs (eps = 1,
centres drawn from the data with the same seed), N = 104. Each model gets its own ridge,
the one of {1e-8, 1e-7, ..., 1e-3} with the least free-run rRMSE (3.2) on a validation
set (``pendulum_test_set(50, 300, seed=100 + seed)``); the scores below are on the test
set ``pendulum_test_set(100, 300, seed=1)`` (3 s square waves of amplitude 0.5, Table 3.3).

Closed loop: the thesis's task of units 05-06, the cart position tracks the unit step
(``ke.signals.step_reference``), Q = 120, R = 0.01, |u| <= 1, soft |x| <= 0.8, full
feedback (Algorithm 1), on the true plant, for ``--steps`` steps at each horizon in
``--horizons``. Time per step is the median of the controller's time per step
(lift and solve; the bilinear MPC's includes its condensing, redone every step).

Prints a table per seed and the means; writes benchmarks/results/bilinear.md.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np

import koopedu as ke
from koopedu.course import experiments as ex

OUT = Path(__file__).resolve().parent / "results" / "bilinear.md"
RIDGES = (1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3)
DT = 0.01
MPC = dict(Q=120.0, R=0.01, u_min=-1.0, u_max=1.0, y_min=-0.8, y_max=0.8, output=[0])


def rrmse(model, x0s, Us, X_true) -> float:
    """rRMSE (3.2) of the free runs over the whole set, percent (inf if one diverged)."""
    with np.errstate(over="ignore", invalid="ignore"):
        X = model.simulate(x0s, Us)
        if not np.all(np.isfinite(X)):
            return float("inf")
        return float(100.0 * np.linalg.norm(X - X_true) / np.linalg.norm(X_true))


def fit_both(seed: int, n_val: int):
    """The linear and bilinear models of one seed, each with its validated ridge."""
    plant = ke.CartPendulum()
    data = ex.pendulum_data(seed=seed)
    lift = ke.RBFLift.from_data(data.X, 100, "inverse_quadratic", eps=1.0, seed=seed)
    x0v, Uv = ex.pendulum_test_set(n_val, n_steps=300, seed=100 + seed)
    Xv = plant.simulate(x0v, Uv, DT)
    best = {}
    import warnings

    for name, bilinear in (("linear", False), ("bilinear", True)):
        scores = []
        for ridge in RIDGES:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ke.SpectralWarning)
                t0 = time.perf_counter()
                model = ke.edmd(data, lift, ridge=ridge, bilinear=bilinear)
                fit_time = time.perf_counter() - t0
            scores.append((rrmse(model, x0v, Uv, Xv), ridge, model, fit_time))
        best[name] = min(scores, key=lambda s: s[0])
    return best


def closed_loop_scores(model, bilinear: bool, horizon: int, n_steps: int):
    ctrl = (ke.BilinearMPC if bilinear else ke.KoopmanMPC)(model, horizon=horizon, **MPC)
    ref = ke.signals.step_reference(n_steps, DT)
    run = ke.closed_loop(ke.CartPendulum(), ctrl, ex.HANGING, ref, n_steps, DT,
                         progress=False)
    over = float(max(0.0, np.max(np.abs(run.x[0])) - 0.8))
    return dict(rmse=run.rmse(), over=over, ms=1e3 * float(np.median(run.solve_times)),
                ok=bool(run.ok.all()))


def run_seed(seed: int, horizons, n_steps: int, n_val: int, n_test: int) -> list[dict]:
    best = fit_both(seed, n_val)
    plant = ke.CartPendulum()
    x0s, Us = ex.pendulum_test_set(n_test, n_steps=300, seed=1)
    Xt = plant.simulate(x0s, Us, DT)
    rows = []
    for name in ("linear", "bilinear"):
        _, ridge, model, fit_time = best[name]
        with np.errstate(over="ignore", invalid="ignore"):
            X = model.simulate(x0s, Us)
        err = np.sqrt(np.mean((X - Xt) ** 2, axis=2)).mean(axis=1)          # (3.1), per state
        row = dict(seed=seed, model=name, ridge=ridge, fit_s=fit_time,
                   rrmse=rrmse(model, x0s, Us, Xt), rmse_x=float(err[0]),
                   rmse_theta=float(err[2]))
        for Np in horizons:
            row[Np] = closed_loop_scores(model, name == "bilinear", Np, n_steps)
        rows.append(row)
    return rows


def table(rows, horizons, n_steps) -> str:
    head = ("| seed | model | ridge | free-run rRMSE (3.2), % | RMSE x, m | RMSE theta, rad | "
            + " | ".join(f"Np={Np}: RMSE x, m | max |x| - 0.8, m | ms/step" for Np in horizons)
            + " |")
    sep = "|" + "---|" * (6 + 3 * len(horizons))
    lines = [head, sep]
    for r in rows:
        cells = [str(r["seed"]), r["model"], f"{r['ridge']:g}", f"{r['rrmse']:.2f}",
                 f"{r['rmse_x']:.4f}", f"{r['rmse_theta']:.4f}"]
        for Np in horizons:
            c = r[Np]
            cells += [f"{c['rmse']:.4f}" + ("" if c["ok"] else " (failed steps)"),
                      f"{c['over']:.3f}", f"{c['ms']:.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    for name in ("linear", "bilinear"):
        sub = [r for r in rows if r["model"] == name]
        cells = ["mean", name, "", f"{np.mean([r['rrmse'] for r in sub]):.2f}",
                 f"{np.mean([r['rmse_x'] for r in sub]):.4f}",
                 f"{np.mean([r['rmse_theta'] for r in sub]):.4f}"]
        for Np in horizons:
            cells += [f"{np.mean([r[Np]['rmse'] for r in sub]):.4f}",
                      f"{np.max([r[Np]['over'] for r in sub]):.3f}",
                      f"{np.mean([r[Np]['ms'] for r in sub]):.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one seed, 100 closed-loop steps")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--horizons", type=int, nargs="+", default=[10, 100])
    ap.add_argument("--steps", type=int, default=1000, help="closed-loop steps (dt = 0.01 s)")
    ap.add_argument("--no-write", action="store_true", help="do not write the results file")
    args = ap.parse_args(argv)
    seeds = args.seeds[:1] if args.quick else args.seeds
    n_steps = 100 if args.quick else args.steps
    n_val, n_test = (10, 20) if args.quick else (50, 100)
    t0 = time.perf_counter()
    rows = []
    for seed in seeds:
        rows += run_seed(seed, args.horizons, n_steps, n_val, n_test)
    text = table(rows, args.horizons, n_steps)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    footer = (f"\n\n{len(seeds)} seed(s), {n_steps} closed-loop steps, test set of {n_test} "
              f"free runs of 300 steps; {platform.processor() or platform.machine()}, "
              f"{os.cpu_count()} cores, load average {load:.1f} at the end, "
              f"{time.perf_counter() - t0:.0f} s in all.")
    print(text + footer)
    if not (args.quick or args.no_write):
        OUT.write_text("# Linear against bilinear Koopman on the cart-pendulum\n\n"
                       "`python benchmarks/bilinear.py` (see its docstring for the setting)\n\n"
                       + text + footer + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
