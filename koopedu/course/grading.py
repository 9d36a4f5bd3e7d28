"""Grading without nbgrader: run a learner's notebook with the master's hidden tests in a
fresh kernel of this very interpreter and count the points of each check cell."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

from .markers import _nbgrader, _source

__all__ = ["GradeReport", "grade"]


@dataclass
class GradeReport:
    """Points per graded cell after running a learner's notebook with the hidden tests.

    Attributes
    ----------
    notebook : Path
    rows : list of (grade_id, points earned, points possible, error or "")
    """

    notebook: Path
    rows: list[tuple[str, float, float, str]] = field(default_factory=list)

    @property
    def score(self) -> float:
        return sum(r[1] for r in self.rows)

    @property
    def max_score(self) -> float:
        return sum(r[2] for r in self.rows)

    def text(self) -> str:
        width = max([len(r[0]) for r in self.rows] + [8])
        lines = [f"{self.notebook}:"]
        for gid, got, possible, err in self.rows:
            line = f"  {gid:<{width}}  {got:g}/{possible:g}"
            if err:
                line += f"  {err}"
            lines.append(line)
        lines.append(f"  {'total':<{width}}  {self.score:g}/{self.max_score:g}")
        return "\n".join(lines)


def _grade_cells(nb) -> dict[str, object]:
    return {m["grade_id"]: c for c in nb.cells
            if (m := _nbgrader(c)).get("grade", False) and not m.get("solution", False)
            and "grade_id" in m}


def grade(submission: str | os.PathLike, master: str | os.PathLike, *, timeout: int = 600,
          output: str | os.PathLike | None = None) -> GradeReport:
    """Grade a learner's notebook with the master's hidden tests (no nbgrader needed).

    Every check cell of the submission (nbgrader ``grade: true``, not a solution cell) is
    replaced by the master's cell with the same ``grade_id``, hidden tests included, as
    nbgrader's autograder does; the notebook is run top to bottom in a fresh kernel of
    the current Python; a check cell earns its ``points`` if it runs without error.

    Parameters
    ----------
    submission : path
        The learner's notebook (released from ``master``, then filled in).
    master : path
        The instructor master in ``solutions/``.
    timeout : int
        Seconds allowed per cell.
    output : path, optional
        Where to write the executed notebook (for feedback).

    Returns
    -------
    GradeReport
    """
    from nbclient import NotebookClient  # imported here: only grading needs a kernel

    sub_nb = nbformat.read(submission, as_version=4)
    master_nb = nbformat.read(master, as_version=4)
    master_cells = _grade_cells(master_nb)
    if not master_cells:
        raise ValueError(f"`master` {master} has no graded cells (nbgrader grade: true)")
    present = _grade_cells(sub_nb)
    for gid, cell in present.items():
        if gid in master_cells:
            cell.source = _source(master_cells[gid])
    for cell in sub_nb.cells:
        if cell.get("cell_type") == "code":
            cell.outputs, cell.execution_count = [], None
    km = _current_env_kernel_manager()
    client = NotebookClient(sub_nb, km=km, timeout=timeout, allow_errors=True,
                            resources={"metadata": {"path": str(Path(submission).parent)}})
    try:
        client.execute(env={**os.environ, "MPLBACKEND": os.environ.get("MPLBACKEND", "Agg")})
    finally:
        if km.has_kernel:
            km.shutdown_kernel(now=True)
    report = GradeReport(Path(submission))
    for gid, mcell in master_cells.items():
        possible = float(_nbgrader(mcell).get("points", 0) or 0)
        cell = present.get(gid)
        if cell is None:
            report.rows.append((gid, 0.0, possible, "cell missing from the submission"))
            continue
        errors = [o for o in cell.get("outputs", []) if o.get("output_type") == "error"]
        if errors:
            ename, evalue = errors[0].get("ename", "Error"), errors[0].get("evalue", "")
            why = f"{ename}: {evalue}" if evalue else (
                f"{ename} (a hidden test failed)" if ename == "AssertionError" else ename)
            report.rows.append((gid, 0.0, possible, why[:160]))
        else:
            report.rows.append((gid, possible, possible, ""))
    if output is not None:
        nbformat.write(sub_nb, output)
    return report


def _current_env_kernel_manager():
    """A kernel manager that starts an IPython kernel of this very interpreter.

    Independent of installed kernel specs (a user-level ``python3`` spec may point at
    another Python), as nbval's ``--nbval-current-env`` does.
    """
    from ipykernel.kernelspec import RESOURCES, get_kernel_dict
    from jupyter_client.kernelspec import KernelSpec, KernelSpecManager
    from jupyter_client.manager import KernelManager

    class _ThisPython(KernelSpecManager):
        def get_kernel_spec(self, kernel_name):
            return KernelSpec(resource_dir=RESOURCES, **get_kernel_dict())

    return KernelManager(kernel_name="koopedu-this-python", kernel_spec_manager=_ThisPython())
