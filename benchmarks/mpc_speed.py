"""Speed of Koopman MPC against nonlinear MPC on the cart-pendulum (thesis 3.4-3.6, Table 3.5).

Run:  python benchmarks/mpc_speed.py            (about 1-3 minutes on 2 cores)
      python benchmarks/mpc_speed.py --quick    (fewer steps, for a smoke test)
      python benchmarks/mpc_speed.py --dense-only   (only the dense DAQP rows, with and
                                                 without the soft output bound; no file)

Measures, in one process on one machine, the median time per closed-loop step of

* KoopmanMPC, direct path (the precomputed dense QP (2.42) handed to DAQP, and to OSQP),
  including the lift z0 = psi(x_k), without output bounds and with the thesis's soft
  bound |y| <= 0.8 m (one slack per step: 100 more QP variables);
* KoopmanMPC through the compiled CVXPY problem (DPP parameters, OSQP);
* NonlinearMPC with CasADi + IPOPT (multiple shooting, RK4, SX, warm-started);
* NonlinearMPC with SLSQP single shooting and finite differences (a few steps only: the
  analogue of the thesis's fmincon);

and the ratios to the direct path, the tracking RMSE of the full 10 s step reference
(-0.3 m to +0.3 m at 2.5 s) for Koopman MPC and IPOPT, and the time per step of the dense
QP for lift sizes N = 25 ... 400 at Np = 100 (flat in N: the QP has m Np = 100 variables
whatever N is, thesis 2.7.3). Writes benchmarks/results/mpc_speed.md.

Setup (thesis 3.3-3.4 and Table 3.4): dt = 0.01 s, 20 x 1000 steps of the sinusoids
(3.3) from [0, 0, pi, 0], inverse-quadratic RBFs (eps = 1) centred on random data points
plus the state, ridge 1e-8; Np = 100, Q = 120, R = 0.01, |u| <= 1 (and |y| <= 0.8 m for
the bounded rows). The cart-pendulum has the physical parameters of
:class:`koopedu.CartPendulum`, not the thesis's Table 3.1 (see that class).
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np

import koopedu as ke

DT = 0.01
X0 = np.array([0.0, 0.0, np.pi, 0.0])
KW = dict(Q=120.0, R=0.01, u_min=-1.0, u_max=1.0, output=[0])
BOUNDED = dict(KW, y_min=-0.8, y_max=0.8)            # soft, one slack per step
HORIZON = 100
RESULTS = Path(__file__).resolve().parent / "results" / "mpc_speed.md"


def pendulum_model(data, n_lift: int, seed: int = 0):
    """The state plus n_lift - 4 inverse-quadratic RBFs: a lift of dimension n_lift."""
    lift = ke.RBFLift.from_data(data.X, n_lift - 4, "inverse_quadratic", eps=1.0, seed=seed)
    return ke.edmd(data, lift, ridge=1e-8)


def run(controller, ref, n_steps, label):
    t0 = time.perf_counter()
    r = ke.closed_loop(ke.CartPendulum(), controller, X0, ref, n_steps, DT, progress=False,
                       label=label)
    r.info["wall"] = time.perf_counter() - t0
    return r


def output_bound_table(model, n_steps):
    """Markdown rows: the dense DAQP step without and with the soft bound |y| <= 0.8 m
    (one slack per step), on the step reference (bound never binds) and on the sine of
    amplitude 1 m (it binds near the peaks)."""
    refs = {"step": ke.signals.step_reference(1000, DT),
            "sine": ke.signals.sine_reference(1000, DT, amplitude=1.0, period=5.0)}
    lines = ["| reference | output bound | QP variables | median ms/step | steps where the "
             "bound binds | RMSE [m] |", "|---|---|---|---|---|---|"]
    for name, ref in refs.items():
        base = None
        for label, kw in [("none", KW), ("soft, |y| <= 0.8", BOUNDED)]:
            ctrl = ke.KoopmanMPC(model, HORIZON, **kw)
            r = run(ctrl, ref, n_steps, f"{name}, {label}")
            med = r.median_solve_time()
            base = med if base is None else base
            binds = int(np.sum(np.any(np.abs(r.y_pred[0, :, 1:]) >= 0.8 - 1e-6, axis=1)))
            lines.append(f"| {name} | {label} | {ctrl.n_var} | {1e3 * med:.3f} "
                         f"({med / base:.2f}x) | {binds} of {r.n_steps} | {r.rmse():.4f} |")
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer steps (smoke test)")
    ap.add_argument("--slsqp-steps", type=int, default=3)
    ap.add_argument("--dense-only", action="store_true",
                    help="only the dense DAQP rows, with and without output bounds")
    args = ap.parse_args(argv)
    n_steps = 200 if args.quick else 1000
    n_size_steps = 100 if args.quick else 300

    pend = ke.CartPendulum()
    data = ke.collect(pend, X0, ke.signals.sinusoids(20, 1000, DT, seed=0), DT)
    model = pendulum_model(data, 104)
    ref = ke.signals.step_reference(1000, DT)           # -0.3 -> +0.3 m at 2.5 s, 10 s

    bound_lines = output_bound_table(model, n_steps)
    if args.dense_only:
        print("\n".join(bound_lines))
        return
    runs = {}
    runs["KoopmanMPC direct (DAQP)"] = run(ke.KoopmanMPC(model, HORIZON, **KW), ref, n_steps,
                                           "KoopmanMPC direct (DAQP)")
    runs["KoopmanMPC direct (OSQP)"] = run(ke.KoopmanMPC(model, HORIZON, solver="osqp", **KW),
                                           ref, n_steps, "KoopmanMPC direct (OSQP)")
    runs["KoopmanMPC CVXPY (OSQP)"] = run(ke.KoopmanMPC(model, HORIZON, path="cvxpy", **KW),
                                          ref, n_steps, "KoopmanMPC CVXPY (OSQP)")
    runs["NonlinearMPC ipopt"] = run(ke.NonlinearMPC(pend, DT, HORIZON, **KW), ref, n_steps,
                                     "NonlinearMPC ipopt")
    runs["NonlinearMPC slsqp"] = run(ke.NonlinearMPC(pend, DT, HORIZON, method="slsqp", **KW),
                                     ref, args.slsqp_steps, "NonlinearMPC slsqp")

    base = runs["KoopmanMPC direct (DAQP)"].median_solve_time()
    lines = []
    lines.append("# Koopman MPC vs nonlinear MPC: time per step (cart-pendulum, Np = 100)\n")
    lines.append(f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} "
                 f"cores, Python {platform.python_version()}; load average at start "
                 f"{os.getloadavg()[0]:.1f}. Command: `python benchmarks/mpc_speed.py"
                 f"{' --quick' if args.quick else ''}`.\n")
    lines.append("| controller | steps | median ms/step | ratio to direct (DAQP) | "
                 "tracking RMSE [m] | failed |")
    lines.append("|---|---|---|---|---|---|")
    for name, r in runs.items():
        med = r.median_solve_time()
        rm = f"{r.rmse():.4f}" if r.n_steps == n_steps else "(few steps)"
        lines.append(f"| {name} | {r.n_steps} | {1e3 * med:.3f} | {med / base:.1f} | {rm} | "
                     f"{r.n_failed} |")
    rk, rn = runs["KoopmanMPC direct (DAQP)"], runs["NonlinearMPC ipopt"]
    lines.append("")
    lines.append(f"RMSE ratio Koopman / IPOPT on the {n_steps * DT:g} s step: "
                 f"{rk.rmse() / rn.rmse():.3f} (target <= 1.2). max |u| Koopman: "
                 f"{np.max(np.abs(rk.u)):.6f} (bound 1).")
    lines.append(f"Whole {n_steps * DT:g} s simulation: Koopman direct "
                 f"{rk.info['wall']:.2f} s, IPOPT {rn.info['wall']:.2f} s (thesis Table 3.5: "
                 "KMPC 0.69 s, fmincon NMPC 560.2 s). SLSQP extrapolated to 1000 steps: "
                 f"{1000 * runs['NonlinearMPC slsqp'].median_solve_time():.0f} s.\n")

    lines.append("## The soft output bound (dense DAQP, Np = 100)\n")
    lines.extend(bound_lines)
    lines.append("")
    lines.append("One slack per step doubles the QP. A step first solves the box-only QP and "
                 "keeps its plan when it meets the bound (then exactly optimal), then the "
                 "hard-bounded QP, kept when its multipliers are below the l1 weight (the "
                 "exact-penalty certificate); only a step whose bound must be violated "
                 "solves the QP with the slacks.\n")

    # Lift size: the dense QP does not grow with N.
    lines.append("## Time per step against the lift dimension N (Np = 100, DAQP direct)\n")
    lines.append("| N | median ms/step (lift + QP) | ratio to N = 25 |")
    lines.append("|---|---|---|")
    t25 = None
    for N in (25, 50, 100, 200, 400):
        r = run(ke.KoopmanMPC(pendulum_model(data, N), HORIZON, **KW), ref, n_size_steps,
                f"N={N}")
        med = r.median_solve_time()
        t25 = med if t25 is None else t25
        lines.append(f"| {N} | {1e3 * med:.3f} | {med / t25:.2f} |")
    lines.append("")
    lines.append("Targets: direct median <= 0.5 ms/step including the lift; IPOPT / direct "
                 ">= 10; the N = 400 time within 1.5x of the N = 25 time. Timings on a shared "
                 "machine are noisy: compare ratios measured in the same run.")
    text = "\n".join(lines) + "\n"
    print(text)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(text)
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
