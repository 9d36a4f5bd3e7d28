"""Time per plan of the convex landing reference (koopedu.landing.fuel_optimal).

The Koopman landing campaign calls ``fuel_optimal`` once per start, so its time per plan
matters. Run from the repository root::

    python benchmarks/reference_speed.py                    # 10 dispersed planar starts
    git show REV:koopedu/landing/reference.py > /tmp/reference_before.py
    python benchmarks/reference_speed.py --before /tmp/reference_before.py

With ``--before`` an older ``reference.py`` (a single-module version that imports its
helpers relative to ``koopedu.landing``) is loaded as a module beside this tree's, and
the two are timed alternately on the same starts in one process; the paired median
ratio is the number to read (machine load makes absolute times noisy). The problems of
both are built before the timing starts.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
import warnings

import numpy as np

import koopedu as ke
from koopedu.landing import fuel_optimal


def load_before(path: str):
    name = "koopedu.landing._reference_before"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module.fuel_optimal


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10, help="dispersed planar starts")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--before", help="path of an older reference.py to compare with")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")  # solver accuracy warnings of single solves
    lander = ke.PlanarLander()
    X0 = ke.landing.dispersed_initial_states(args.n, seed=0, lander=lander)
    variants = {"this tree": fuel_optimal}
    if args.before:
        variants["before"] = load_before(args.before)
    for f in variants.values():
        f(lander, X0[:, 0])
    times = {k: [] for k in variants}
    solves = {k: [] for k in variants}
    fuel = {k: [] for k in variants}
    for rep in range(args.repeat):
        for j in range(args.n):
            order = list(variants) if (j + rep) % 2 else list(variants)[::-1]
            for k in order:
                t0 = time.perf_counter()
                plan = variants[k](lander, X0[:, j])
                times[k].append(time.perf_counter() - t0)
                if rep == 0:
                    solves[k].append(plan.n_solves)
                    fuel[k].append(plan.fuel)
    print(f"{args.n} dispersed planar starts x {args.repeat}, alternating, one process")
    for k in variants:
        t = np.array(times[k])
        print(f"{k:10s}: median {np.median(t) * 1e3:6.0f} ms per plan, "
              f"{np.mean(solves[k]):.1f} convex solves per plan, "
              f"{np.median(t) / np.mean(solves[k]) * 1e3:.1f} ms per solve")
    if args.before:
        ratio = np.median(np.array(times["this tree"]) / np.array(times["before"]))
        dfuel = np.subtract(fuel["this tree"], fuel["before"])
        print(f"paired median ratio this tree / before: {ratio:.3f}; fuel difference "
              f"mean {dfuel.mean():+.3f} kg, max |.| {np.abs(dfuel).max():.3f} kg")


if __name__ == "__main__":
    main()
