"""Linear against bilinear Koopman predictors and controllers on the cart-pendulum: the
same lift, the same data, z+ = A z + B u (``ke.edmd``) against
z+ = A z + B u + u H z (``ke.edmd(..., bilinear=True)``), KoopmanMPC against BilinearMPC
(one QP per step, linearized along the shifted previous plan).

Run:  python benchmarks/bilinear.py                 (several minutes on 2 idle cores)
      python benchmarks/bilinear.py --quick         (one seed, short runs: a smoke test)

Setting (the course's, units 03-06): ``koopedu.course.experiments.pendulum_data(seed)``,
20 trajectories of 1000 steps at dt = 0.01 s from the hanging rest state under random
sinusoids (|u| < 1); the lift is the state plus 100 inverse-quadratic RBFs (eps = 1,
centres drawn from the data with the same seed), N = 104. The normal equations of
``ke.edmd`` (:func:`koopedu.regression.normal_equations`) and of the bilinear fit
(:func:`koopedu.bilinear.bilinear_normal_equations`) are formed once and solved for each
ridge in {1e-8, 1e-7, ..., 1e-3}, as the two fits do; each model is scored at the course's
ridge (1e-8, ``pendulum_model``'s default) and at its validated ridge, the one with the
least free-run rRMSE (3.2) on a validation set (``pendulum_test_set(50, 300,
seed=100 + seed)``). Free-run scores are on the test set ``pendulum_test_set(100, 300,
seed=1)`` (3 s square waves of amplitude 0.5, Table 3.3).

Closed loop: the thesis's task of units 05-06, the cart position tracks the unit step
(``ke.signals.step_reference``), Q = 120, R = 0.01, |u| <= 1, soft |x| <= 0.8, full
feedback (Algorithm 1), on the true plant, for ``--steps`` steps at each horizon in
``--horizons``. Time per step is the median of the controller's time per step
(lift and solve; the bilinear MPC's includes its condensing, redone every step, O(Np^2 N^2)),
with one BLAS thread (set before numpy is imported, unless the environment sets it: on a
shared machine threaded BLAS on the bilinear MPC's many small products was 10x slower).

Second task, where the lifted input is not additive: the control-affine map
x1+ = x1 + 0.1 x2, x2+ = 0.9 x2 + (0.1 + 0.3 x1) u (dt = 0.1 s), whose input gain changes
sign at x1 = -1/3, with the identity lift (so the bilinear model is exact and the linear
one is EDMD's best z+ = A z + B u); data: 50 trajectories of 40 steps from states and
inputs uniform in [-1, 1] (the seed draws them); x1 tracks a square wave of amplitude 0.6
and period 10 s for 300 steps, Np = 20, Q = 10, R = 0.01, |u| <= 1, full feedback, with
IPOPT nonlinear MPC on the true map as the reference.

Prints a table per seed and the means; writes benchmarks/results/bilinear.md.
"""

from __future__ import annotations

import argparse
import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")      # before numpy: one BLAS thread (see the docstring)

import platform  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402

import koopedu as ke  # noqa: E402
from koopedu.bilinear import bilinear_normal_equations  # noqa: E402
from koopedu.course import experiments as ex  # noqa: E402
from koopedu.regression import normal_equations  # noqa: E402

OUT = Path(__file__).resolve().parent / "results" / "bilinear.md"
RIDGES = (1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3)
DT = 0.01
COURSE_RIDGE = 1e-8                       # the course's pendulum_model default
MPC = dict(Q=120.0, R=0.01, u_min=-1.0, u_max=1.0, y_min=-0.8, y_max=0.8, output=[0])


def rrmse(model, x0s, Us, X_true) -> float:
    """rRMSE (3.2) of the free runs over the whole set, percent (inf if one diverged)."""
    with np.errstate(over="ignore", invalid="ignore"):
        X = model.simulate(x0s, Us)
        if not np.all(np.isfinite(X)):
            return float("inf")
        return float(100.0 * np.linalg.norm(X - X_true) / np.linalg.norm(X_true))


def solve_ridges(G, V, ridges):
    """[A B (H)] for each ridge from the normal equations G, V: the Cholesky solve of
    :func:`koopedu.edmd` and :func:`koopedu.bilinear.bilinear_edmd`, the lifting and the
    products done once for all ridges."""
    out = {}
    for ridge in ridges:
        Greg = G + ridge * np.eye(G.shape[0])
        out[ridge] = scipy.linalg.cho_solve(scipy.linalg.cho_factor(Greg), V.T).T
    return out


def fit_both(seed: int, n_val: int):
    """The linear and bilinear models of one seed at every ridge, and the validated ridge
    of each (the least free-run rRMSE on the validation set)."""
    plant = ke.CartPendulum()
    data = ex.pendulum_data(seed=seed)
    lift = ke.RBFLift.from_data(data.X, 100, "inverse_quadratic", eps=1.0, seed=seed)
    N, C = lift.n_lift, lift.state_matrix()
    x0v, Uv = ex.pendulum_test_set(n_val, n_steps=300, seed=100 + seed)
    Xv = plant.simulate(x0v, Uv, DT)
    models = {"linear": {}, "bilinear": {}}
    for ridge, M in solve_ridges(*normal_equations(data, lift), RIDGES).items():
        models["linear"][ridge] = ke.KoopmanPredictor(M[:, :N], M[:, N:], C, lift, dt=DT)
    for ridge, M in solve_ridges(*bilinear_normal_equations(data, lift), RIDGES).items():
        H = M[:, N + 1:].reshape(N, 1, N).transpose(1, 0, 2)
        models["bilinear"][ridge] = ke.BilinearPredictor(M[:, :N], M[:, N:N + 1], H, C, lift,
                                                         dt=DT)
    validated = {name: min(RIDGES, key=lambda r: rrmse(models[name][r], x0v, Uv, Xv))
                 for name in models}
    return models, validated


def closed_loop_scores(model, bilinear: bool, horizon: int, n_steps: int):
    ctrl = (ke.BilinearMPC if bilinear else ke.KoopmanMPC)(model, horizon=horizon, **MPC)
    ref = ke.signals.step_reference(n_steps, DT)
    run = ke.closed_loop(ke.CartPendulum(), ctrl, ex.HANGING, ref, n_steps, DT,
                         progress=False)
    over = float(max(0.0, np.max(np.abs(run.x[0])) - 0.8))
    return dict(rmse=run.rmse(), over=over, ms=1e3 * float(np.median(run.solve_times)),
                ok=bool(run.ok.all()))


def run_seed(seed: int, horizons, n_steps: int, n_val: int, n_test: int) -> list[dict]:
    models, validated = fit_both(seed, n_val)
    plant = ke.CartPendulum()
    x0s, Us = ex.pendulum_test_set(n_test, n_steps=300, seed=1)
    Xt = plant.simulate(x0s, Us, DT)
    rows = []
    for name in ("linear", "bilinear"):
        for ridge in sorted({COURSE_RIDGE, validated[name]}):
            model = models[name][ridge]
            with np.errstate(over="ignore", invalid="ignore"):
                X = model.simulate(x0s, Us)
                err = np.sqrt(np.mean((X - Xt) ** 2, axis=2)).mean(axis=1)   # (3.1)
            row = dict(seed=seed, model=name, ridge=ridge,
                       why="validated" if ridge == validated[name] else "course",
                       rrmse=rrmse(model, x0s, Us, Xt), rmse_x=float(err[0]),
                       rmse_theta=float(err[2]))
            for Np in horizons:
                row[Np] = closed_loop_scores(model, name == "bilinear", Np, n_steps)
            rows.append(row)
            print(row, flush=True)
    return rows


def sign_change_task(seed: int, n_steps: int = 300) -> dict[str, tuple[float, float]]:
    """RMSE of x1 and median ms per step of the linear, bilinear and nonlinear MPCs on the
    map whose input gain changes sign (see the module notes)."""
    from koopedu.systems import DiscreteSystem, ops

    dt = 0.1
    plant = DiscreteSystem(lambda x, u: ops.vstack([x[0] + 0.1 * x[1],
                                                    0.9 * x[1] + (0.1 + 0.3 * x[0]) * u[0]]),
                           2, 1, dt=dt)
    rng = np.random.default_rng(seed)
    data = ke.collect(plant, rng.uniform(-1, 1, (2, 50)), rng.uniform(-1, 1, (1, 50, 40)), dt)
    linear = ke.edmd(data, ke.IdentityLift(2))
    bilinear = ke.edmd(data, ke.IdentityLift(2), bilinear=True)
    t = np.arange(n_steps + 1)
    ref = (0.6 * np.sign(np.sin(2 * np.pi * t * dt / 10.0)))[None, :]
    kw = dict(Q=10.0, R=0.01, u_min=-1.0, u_max=1.0, output=[0])
    out = {}
    for name, ctrl in [("linear", ke.KoopmanMPC(linear, horizon=20, **kw)),
                       ("bilinear", ke.BilinearMPC(bilinear, horizon=20, **kw)),
                       ("nonlinear (IPOPT)", ke.NonlinearMPC(plant, dt, horizon=20, **kw))]:
        with np.errstate(over="ignore", invalid="ignore"):
            run = ke.closed_loop(plant, ctrl, np.zeros(2), ref, n_steps, dt, progress=False)
        out[name] = (run.rmse(), 1e3 * float(np.median(run.solve_times)))
    return out


def sign_change_table(results: dict[int, dict]) -> str:
    names = list(next(iter(results.values())))
    lines = ["| seed | " + " | ".join(f"{n}: RMSE x1 | ms/step" for n in names) + " |",
             "|" + "---|" * (1 + 2 * len(names))]
    for seed, res in results.items():
        lines.append(f"| {seed} | " + " | ".join(f"{res[n][0]:.5g} | {res[n][1]:.2f}"
                                                 for n in names) + " |")
    return "\n".join(lines)


def table(rows, horizons, n_steps) -> str:
    head = ("| seed | model | ridge (chosen by) | free-run rRMSE (3.2), % | RMSE x, m | RMSE theta, rad | "
            + " | ".join(f"Np={Np}: RMSE x, m | max |x| - 0.8, m | ms/step" for Np in horizons)
            + " |")
    sep = "|" + "---|" * (6 + 3 * len(horizons))
    lines = [head, sep]
    for r in rows:
        cells = [str(r["seed"]), r["model"], f"{r['ridge']:g} ({r['why']})", f"{r['rrmse']:.2f}",
                 f"{r['rmse_x']:.4f}", f"{r['rmse_theta']:.4f}"]
        for Np in horizons:
            c = r[Np]
            cells += [f"{c['rmse']:.4f}" + ("" if c["ok"] else " (failed steps)"),
                      f"{c['over']:.3f}", f"{c['ms']:.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    for name, why in [("linear", "course"), ("linear", "validated"), ("bilinear", "course"),
                      ("bilinear", "validated")]:
        sub = [r for r in rows if r["model"] == name and r["why"] == why]
        if len(rows) <= 4 or not sub:
            continue
        cells = ["mean", name, why, f"{np.mean([r['rrmse'] for r in sub]):.2f}",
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
    ap.add_argument("--sign-change-only", action="store_true",
                    help="only the second task (the map whose input gain changes sign)")
    args = ap.parse_args(argv)
    seeds = args.seeds[:1] if args.quick else args.seeds
    n_steps = 100 if args.quick else args.steps
    n_val, n_test = (10, 20) if args.quick else (50, 100)
    t0 = time.perf_counter()
    rows = []
    if not args.sign_change_only:
        for seed in seeds:
            rows += run_seed(seed, args.horizons, n_steps, n_val, n_test)
    text = table(rows, args.horizons, n_steps) if rows else ""
    text += ("\n\nThe map whose input gain changes sign (identity lift, Np = 20):\n\n"
             + sign_change_table({seed: sign_change_task(seed, 100 if args.quick else 300)
                                  for seed in seeds}))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    footer = ("\n\n" + ("" if args.sign_change_only else
                          f"{n_steps} closed-loop steps, test set of {n_test} free runs of "
                          "300 steps; ")
              + f"{len(seeds)} seed(s); {platform.processor() or platform.machine()}, "
              f"{os.cpu_count()} cores, load average {load:.1f} at the end, "
              f"{time.perf_counter() - t0:.0f} s in all.")
    print(text + footer)
    if not (args.quick or args.no_write or args.sign_change_only):
        OUT.write_text("# Linear against bilinear Koopman on the cart-pendulum\n\n"
                       "`python benchmarks/bilinear.py` (see its docstring for the setting)\n\n"
                       + text + footer + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
