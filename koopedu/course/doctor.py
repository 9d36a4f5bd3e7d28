"""``koopedu doctor``: an environment check a learner runs when something is off.

Each check is a small function returning a :class:`Finding` (what it looked at, the
version or result, and whether the course needs it); :func:`doctor` runs them all,
prints one line each and tells what to install when a needed piece is missing::

    koopedu doctor            # or: python -m koopedu.course doctor

The solver checks do more than import: each QP solver (OSQP, DAQP, Clarabel) solves a
two-variable box-constrained QP through cvxpy, and CasADi's IPOPT solves a one-variable
NLP, min (x - 2)^2, whose minimiser x = 2 is known exactly.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import platform
import sys
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["Finding", "doctor", "CHECKS"]


@dataclass
class Finding:
    """One line of the report.

    Attributes
    ----------
    name : str
        What was checked ("numpy", "cvxpy solver OSQP", "Jupyter kernel", ...).
    ok : bool
        True if it is there and works.
    detail : str
        Version, result, or what went wrong.
    needed : bool
        True if the course cannot run without it (a missing optional piece, such as
        JupyterLab when only the library is used, is reported but does not fail).
    fix : str
        What to run when it is missing or broken.
    """

    name: str
    ok: bool
    detail: str
    needed: bool = True
    fix: str = ""

    def line(self) -> str:
        mark = "ok  " if self.ok else ("FAIL" if self.needed else "warn")
        text = f"[{mark}] {self.name:<28} {self.detail}"
        if not self.ok and self.fix:
            text += f"  -> {self.fix}"
        return text


def _version(dist: str) -> str | None:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


def _package(module: str, dist: str | None = None, needed: bool = True,
             extra: str = "") -> Callable[[], Finding]:
    """A check that ``module`` imports; reports the distribution's version."""

    def check() -> Finding:
        fix = f"pip install -e '.[{extra}]'" if extra else f"pip install {dist or module}"
        try:
            mod = importlib.import_module(module)
        except Exception as err:  # noqa: BLE001 - any import failure is the finding
            return Finding(module, False, f"not importable ({type(err).__name__}: {err})",
                           needed, fix)
        version = _version(dist or module) or getattr(mod, "__version__", "?")
        return Finding(module, True, str(version), needed)

    check.__name__ = f"check_{module}"
    return check


def check_python() -> Finding:
    ok = sys.version_info >= (3, 10)
    return Finding("Python", ok, f"{platform.python_version()} ({sys.executable})", True,
                   "koopedu needs Python >= 3.10")


def check_koopedu() -> Finding:
    import koopedu

    return Finding("koopedu", True, f"{_version('koopedu') or '?'} ({koopedu.__file__})")


def _qp_solver(solver: str) -> Callable[[], Finding]:
    """Solve min ||x - (2, -2)||^2 s.t. -1 <= x <= 1 with ``solver``; x* = (1, -1)."""

    def check() -> Finding:
        name = f"cvxpy solver {solver}"
        try:
            import cvxpy as cp
            import numpy as np

            if solver not in cp.installed_solvers():
                return Finding(name, False, "not installed", True,
                               f"pip install {solver.lower()}")
            x = cp.Variable(2)
            prob = cp.Problem(cp.Minimize(cp.sum_squares(x - np.array([2.0, -2.0]))),
                              [x <= 1, x >= -1])
            prob.solve(solver=solver)
            err = float(np.max(np.abs(x.value - np.array([1.0, -1.0]))))
        except Exception as exc:  # noqa: BLE001 - a broken solver is the finding
            return Finding(name, False, f"tiny QP failed ({type(exc).__name__}: {exc})",
                           True, f"pip install --force-reinstall {solver.lower()}")
        ok = prob.status == "optimal" and err < 1e-3
        return Finding(name, ok, f"tiny QP {prob.status}, |x - x*| = {err:.1e}", True,
                       f"pip install --force-reinstall {solver.lower()}")

    check.__name__ = f"check_{solver.lower()}"
    return check


def check_ipopt() -> Finding:
    """CasADi's IPOPT on min (x - 2)^2: the minimiser is x = 2."""
    name = "casadi IPOPT"
    try:
        import casadi

        x = casadi.MX.sym("x")
        solver = casadi.nlpsol("doctor", "ipopt", {"x": x, "f": (x - 2) ** 2},
                               {"ipopt.print_level": 0, "print_time": 0,
                                "ipopt.sb": "yes"})
        xs = float(solver(x0=0.0)["x"])
        status = solver.stats()["return_status"]
    except Exception as exc:  # noqa: BLE001
        return Finding(name, False, f"tiny NLP failed ({type(exc).__name__}: {exc})", True,
                       "pip install --force-reinstall casadi")
    ok = abs(xs - 2.0) < 1e-6
    return Finding(name, ok, f"casadi {casadi.__version__}, tiny NLP {status}, x = {xs:.6f}",
                   True, "pip install --force-reinstall casadi")


def check_backend() -> Finding:
    try:
        import matplotlib
    except ImportError:
        return Finding("matplotlib backend", False, "matplotlib missing", True,
                       "pip install matplotlib")
    return Finding("matplotlib backend", True, matplotlib.get_backend())


def check_kernel() -> Finding:
    """The kernel spec JupyterLab starts for the notebooks (``python3``) and its Python."""
    name = "Jupyter kernel python3"
    try:
        from jupyter_client.kernelspec import KernelSpecManager, NoSuchKernel

        try:
            spec = KernelSpecManager().get_kernel_spec("python3")
        except NoSuchKernel:
            return Finding(name, False, "no python3 kernel spec", False,
                           "pip install ipykernel")
    except ImportError:
        return Finding(name, False, "jupyter_client missing", False,
                       "pip install -e '.[lab]'")
    argv0 = spec.argv[0] if spec.argv else "?"
    return Finding(name, True, f"{spec.display_name}: {argv0} ({spec.resource_dir})", False)


CHECKS: list[Callable[[], Finding]] = [
    check_python,
    check_koopedu,
    _package("numpy"),
    _package("scipy"),
    _package("cvxpy"),
    _qp_solver("OSQP"),
    _qp_solver("DAQP"),
    _qp_solver("CLARABEL"),
    check_ipopt,
    _package("matplotlib"),
    check_backend,
    _package("ipykernel", needed=False, extra="lab"),
    check_kernel,
    _package("jupyterlab", needed=False, extra="lab"),
    _package("ipywidgets", needed=False, extra="lab"),
    _package("jupyterlab_widgets", "jupyterlab-widgets", needed=False, extra="lab"),
]


def doctor(checks: list[Callable[[], Finding]] | None = None, out=None) -> int:
    """Run every check, print one line each, return the exit status.

    Parameters
    ----------
    checks : list of callables returning :class:`Finding`, optional
        Default :data:`CHECKS`.
    out : file, optional
        Where to print (default ``sys.stdout``).

    Returns
    -------
    int
        0 if every needed piece works (missing optional pieces only warn), 1 otherwise,
        with a last line naming what is missing.
    """
    out = out or sys.stdout
    findings = []
    for check in checks if checks is not None else CHECKS:
        finding = check()
        findings.append(finding)
        print(finding.line(), file=out, flush=True)
    broken = [f.name for f in findings if f.needed and not f.ok]
    if broken:
        print(f"koopedu doctor: needed but missing or broken: {', '.join(broken)}", file=out)
        return 1
    print("koopedu doctor: everything the course needs is installed and works", file=out)
    return 0
