"""Solver names and options, checked when a controller is built.

A misspelt solver or option is a classic learner bug, and the solvers treat it
differently (OSQP raises at setup, DAQP and CVXPY's DAQP interface ignore it, IPOPT
returns "Invalid_Option" at the first solve, SciPy warns). Every check here raises a
``ValueError`` at construction that names the bad key and lists the valid ones.
"""

from __future__ import annotations

import functools

import numpy as np

__all__ = ["check_options_dict", "check_keys", "osqp_settings", "daqp_settings",
           "check_cvxpy_solver", "check_ipopt_options", "check_slsqp_options"]

#: scipy.optimize.minimize(method="SLSQP") options (SciPy's documentation of SLSQP).
SLSQP_OPTIONS = ("maxiter", "ftol", "iprint", "disp", "eps", "finite_diff_rel_step")


def check_options_dict(options, name: str = "solver_options") -> dict:
    """``options`` as a new dict (None -> {}); anything else is a ValueError naming ``name``."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"`{name}` must be a dict, got {type(options).__name__}")
    return dict(options)


def check_keys(options: dict, valid, what: str, name: str = "solver_options") -> None:
    """Raise a ValueError naming the keys of ``options`` not in ``valid`` and listing them."""
    unknown = sorted(set(options) - set(valid))
    if unknown:
        raise ValueError(f"`{name}` has unknown {what} settings {unknown}; valid keys are "
                         f"{sorted(valid)}")


@functools.lru_cache(maxsize=1)
def osqp_settings() -> tuple[str, ...]:
    """The names of OSQP's settings (those ``OSQP.setup`` accepts as keywords), read from
    a solver set up on a one-variable problem."""
    import osqp
    import scipy.sparse as sp

    solver = osqp.OSQP()
    one = sp.csc_matrix(np.ones((1, 1)))
    solver.setup(one, np.zeros(1), one, np.zeros(1), np.ones(1), verbose=False)
    return tuple(sorted(k for k in dir(solver.settings) if not k.startswith("_")))


def daqp_settings() -> list[str]:
    """The names of DAQP's settings (``daqp.Model().settings``)."""
    import daqp

    return sorted(daqp.Model().settings)


def _clarabel_settings() -> list[str]:
    import clarabel

    return sorted(k for k in dir(clarabel.DefaultSettings()) if not k.startswith("_"))


#: Valid option names by CVXPY solver, where the solver can list them; the others are
#: checked by a trial solve (their own errors name the bad key).
_CVXPY_KEYS = {"OSQP": osqp_settings, "DAQP": daqp_settings, "CLARABEL": _clarabel_settings}
#: Keywords of ``Problem.solve`` that are CVXPY's, not the solver's.
_CVXPY_OWN = ("verbose", "ignore_dpp", "canon_backend", "enforce_dpp")


def check_cvxpy_solver(solver: str, options: dict) -> str:
    """A CVXPY QP solver name (upper case) that is installed, with options it accepts.

    The name must be in ``cvxpy.installed_solvers()``; the options are checked against
    the solver's own list of settings where it has one (OSQP, DAQP, CLARABEL), and by a
    trial solve of a one-variable QP otherwise (which also proves the solver takes QPs).

    Raises
    ------
    ValueError
        Naming the solver and listing the installed ones, or naming the bad option.
    """
    import cvxpy as cp

    name = str(solver).upper()
    installed = cp.installed_solvers()
    if name not in installed:
        raise ValueError(f"`solver` {name!r} is not an installed CVXPY solver; installed: "
                         f"{installed}")
    own = {k: v for k, v in options.items() if k not in _CVXPY_OWN}
    if name in _CVXPY_KEYS:
        check_keys(own, _CVXPY_KEYS[name](), name)
    x = cp.Variable(1)
    trial = cp.Problem(cp.Minimize(cp.sum_squares(x - 1.0)), [x >= 0.0])
    try:
        trial.solve(solver=name, **options)
    except (cp.error.SolverError, TypeError, ValueError) as exc:
        raise ValueError(f"CVXPY solver {name!r} rejects `solver_options` {sorted(options)} "
                         f"or this problem class: {exc}") from exc
    return name


def check_ipopt_options(options: dict) -> None:
    """Options for CasADi's ``nlpsol(..., "ipopt", ...)``: CasADi's own (``print_time``,
    ...) and IPOPT's (``"ipopt.<name>"``).

    CasADi rejects unknown top-level options when the solver is built; IPOPT only
    reports an unknown or mistyped ``ipopt.*`` option at the first solve
    ("Invalid_Option"), so each one is tried here on a one-variable NLP.
    """
    import casadi as ca

    top = {k: v for k, v in options.items() if not k.startswith("ipopt.")}
    valid_top = list(ca.nlpsol_options("ipopt"))
    check_keys(top, valid_top, "CasADi nlpsol")
    x = ca.SX.sym("x")
    quiet = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"}
    for key, value in options.items():
        if not key.startswith("ipopt."):
            continue
        try:
            trial = ca.nlpsol("trial", "ipopt", {"x": x, "f": (x - 1) ** 2}, {**quiet, key: value})
            trial(x0=0.0)
            status = trial.stats().get("return_status", "")
        except RuntimeError as exc:
            raise ValueError(f"`solver_options` {key!r} = {value!r} is not a valid IPOPT "
                             f"option: {exc}") from exc
        if status == "Invalid_Option":
            raise ValueError(f"`solver_options` {key!r} = {value!r} is not a valid IPOPT "
                             "option (unknown name or wrong type; see IPOPT's options "
                             "reference, https://coin-or.github.io/Ipopt/OPTIONS.html)")


def check_slsqp_options(options: dict) -> None:
    """Options of ``scipy.optimize.minimize(method="SLSQP")`` (SciPy only warns)."""
    check_keys(options, SLSQP_OPTIONS, "SLSQP")
    for key in ("maxiter", "iprint"):
        if key in options and not float(options[key]).is_integer():
            raise ValueError(f"`solver_options` {key!r} must be an integer, got "
                             f"{options[key]!r}")
    for key in ("ftol", "eps"):
        if key in options and not (np.isfinite(options[key]) and options[key] > 0):
            raise ValueError(f"`solver_options` {key!r} must be a positive number, got "
                             f"{options[key]!r}")
