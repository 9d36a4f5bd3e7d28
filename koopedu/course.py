"""Course tooling: release student notebooks from the masters, open the course, grade.

The instructor masters in ``solutions/NN_name.ipynb`` carry nbgrader's markers
(``course/releasing.md`` describes them for instructors). :func:`release_notebook` turns
one master into its student version, the way ``nbgrader generate_assignment`` would:

- in a code cell, ``### BEGIN SOLUTION`` ... ``### END SOLUTION`` (markers included)
  becomes ``# YOUR CODE HERE`` and ``raise NotImplementedError()`` at the indentation of
  the ``BEGIN`` line; if the first line(s) inside the region are ``### STUB: <code>``,
  the ``<code>`` lines replace the ``raise`` (koopedu's extension, for exercises whose
  value later cells need);
- in a markdown cell the region becomes ``YOUR ANSWER HERE``;
- a cell marked ``solution: true`` without markers is replaced as a whole (nbgrader's rule);
- ``### BEGIN HIDDEN TESTS`` ... ``### END HIDDEN TESTS`` is removed;
- outputs and execution counts are removed;
- check cells (nbgrader ``grade: true`` or ``locked: true``) become read-only
  (``deletable: false, editable: false``); solution cells become undeletable, as
  nbgrader's ``LockCells`` does. nbgrader metadata is kept, so the student version also
  works with nbgrader.

Rules (each broken rule is a :class:`ReleaseError` naming the notebook, cell and line):
markers are whole lines in their canonical form; regions are balanced and not nested;
solution markers only in cells with nbgrader ``solution: true``; hidden-test markers only
in cells with nbgrader ``grade: true``; every nbgrader cell has a unique ``grade_id`` and
every grade cell its ``points`` (as nbgrader requires); and no non-trivial line of solution or hidden-test
text may survive in the student notebook unless the master also has it outside any
region (see :func:`trivial_line`).

Command line (console script ``koopedu``)::

    koopedu release [--source solutions] [--dest notebooks] [--check]
    koopedu grade notebooks/03_pendulum_prediction.ipynb [--master solutions/03_...]
    koopedu lab
"""

from __future__ import annotations

import argparse
import copy
import os
import re
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

__all__ = [
    "BEGIN_SOLUTION",
    "END_SOLUTION",
    "BEGIN_HIDDEN",
    "END_HIDDEN",
    "STUB_PREFIX",
    "CODE_STUB",
    "TEXT_STUB",
    "MASTER_PATTERN",
    "Problem",
    "ReleaseError",
    "ReleaseReport",
    "GradeReport",
    "trivial_line",
    "release_notebook",
    "release",
    "notebook_text",
    "grade",
    "main",
]

BEGIN_SOLUTION = "### BEGIN SOLUTION"
END_SOLUTION = "### END SOLUTION"
BEGIN_HIDDEN = "### BEGIN HIDDEN TESTS"
END_HIDDEN = "### END HIDDEN TESTS"
STUB_PREFIX = "### STUB:"
CODE_STUB = ("# YOUR CODE HERE", "raise NotImplementedError()")
TEXT_STUB = "YOUR ANSWER HERE"
MASTER_PATTERN = "[0-9][0-9]_*.ipynb"

# What counts as a marker: the same substrings nbgrader looks for, so that both tools
# agree on which lines are markers. A marker line must then be exactly the canonical form.
_KEYWORDS = {
    "BEGIN SOLUTION": BEGIN_SOLUTION,
    "END SOLUTION": END_SOLUTION,
    "BEGIN HIDDEN TESTS": BEGIN_HIDDEN,
    "END HIDDEN TESTS": END_HIDDEN,
}
_TRIVIAL = frozenset({
    "return", "return None", "pass", "break", "continue", "else:", "try:", "finally:",
    "except Exception:", '"""', "'''", "...", "else", "plt.show()", "fig", "None",
})
_PUNCTUATION = re.compile(r"[\s()\[\]{},:;.`$*\-=|>]*")


# --------------------------------------------------------------------------- errors


@dataclass(frozen=True)
class Problem:
    """One broken release rule, located for a human.

    Attributes
    ----------
    notebook : str
        File name (or ``"<notebook>"`` for an in-memory notebook).
    cell : int
        0-based index of the cell in ``nb.cells``.
    line : int
        1-based line within that cell's source (0 for the whole cell).
    message : str
    cell_id : str or None
    """

    notebook: str
    cell: int
    line: int
    message: str
    cell_id: str | None = None

    def __str__(self) -> str:
        where = f"{self.notebook}: cell {self.cell}"
        if self.cell_id:
            where += f" (id {self.cell_id})"
        if self.line:
            where += f", line {self.line}"
        return f"{where}: {self.message}"


class ReleaseError(ValueError):
    """A master breaks a release rule; ``problems`` lists every one found."""

    def __init__(self, problems: Sequence[Problem]):
        self.problems = list(problems)
        n = len(self.problems)
        head = f"release failed: {n} problem{'s' if n != 1 else ''}"
        super().__init__(head + "\n" + "\n".join(f"  {p}" for p in self.problems))


# --------------------------------------------------------------------------- one notebook


def trivial_line(line: str) -> bool:
    """True for a line too generic to count as leaked solution text.

    Blank lines, comments (``# ...``, which in markdown also covers headings), lines made
    only of brackets and punctuation, lines shorter than 4 characters, and a few keywords
    (``return``, ``pass``, ``else:``, ``plt.show()`` ...).
    """
    s = line.strip()
    return (len(s) < 4 or s.startswith("#") or s in _TRIVIAL
            or _PUNCTUATION.fullmatch(s) is not None)


def _source(cell) -> str:
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else src


def _nbgrader(cell) -> dict:
    meta = cell.get("metadata", {}).get("nbgrader", {})
    return meta if isinstance(meta, dict) else {}


@dataclass
class _CellResult:
    lines: list[str]                       # student lines
    secret: list[tuple[int, str]]          # (1-based master line, text) inside regions
    public: list[str]                      # master lines outside regions


def _marker(line: str) -> str | None:
    """The canonical marker a line is meant to be, or None for an ordinary line."""
    for key in ("BEGIN HIDDEN TESTS", "END HIDDEN TESTS", "BEGIN SOLUTION", "END SOLUTION"):
        if key in line:
            return _KEYWORDS[key]
    return None


def _indent(line: str) -> str:
    return line[: len(line) - len(line.lstrip())]


def _release_cell(cell, index: int, name: str, problems: list[Problem]) -> _CellResult:
    """Transform one cell's source; append rule violations to ``problems``."""
    ctype = cell.get("cell_type")
    meta = _nbgrader(cell)
    is_solution = bool(meta.get("solution", False))
    is_grade = bool(meta.get("grade", False))
    cid = cell.get("id")

    def fail(line: int, message: str) -> None:
        problems.append(Problem(name, index, line, message, cid))

    lines = _source(cell).split("\n")
    out: list[str] = []
    secret: list[tuple[int, str]] = []
    public: list[str] = []
    region: str | None = None             # BEGIN_SOLUTION or BEGIN_HIDDEN while inside
    region_start = 0
    stub_allowed = False
    stub: list[str] = []
    indent = ""
    found_solution = False

    def close_solution() -> None:
        if ctype == "code":
            body = stub if stub else [CODE_STUB[1]]
            out.extend([indent + CODE_STUB[0]] + [indent + s for s in body])
        else:
            out.append(indent + TEXT_STUB)

    for lineno, line in enumerate(lines, start=1):
        mark = _marker(line)
        if mark is not None and line.strip() != mark:
            fail(lineno, f"malformed marker {line.strip()!r}: write exactly {mark!r} on its "
                         "own line")
            continue
        if mark in (BEGIN_SOLUTION, BEGIN_HIDDEN):
            if region is not None:
                fail(lineno, f"nested {mark!r} inside the {region!r} region opened at line "
                             f"{region_start}")
                continue
            if ctype not in ("code", "markdown"):
                fail(lineno, f"{mark!r} in a {ctype} cell (only code and markdown cells)")
            if mark == BEGIN_SOLUTION and not is_solution:
                fail(lineno, f"{BEGIN_SOLUTION!r} in a cell without nbgrader metadata "
                             '"solution": true')
            if mark == BEGIN_HIDDEN and not is_grade:
                fail(lineno, f"{BEGIN_HIDDEN!r} in a cell without nbgrader metadata "
                             '"grade": true')
            region, region_start, indent = mark, lineno, _indent(line)
            stub_allowed, stub = mark == BEGIN_SOLUTION, []
            found_solution |= mark == BEGIN_SOLUTION
            continue
        if mark in (END_SOLUTION, END_HIDDEN):
            opening = BEGIN_SOLUTION if mark == END_SOLUTION else BEGIN_HIDDEN
            if region != opening:
                fail(lineno, f"{mark!r} without a matching {opening!r}"
                     + (f" (the open region is {region!r} from line {region_start})"
                        if region else ""))
                continue
            if region == BEGIN_SOLUTION:
                close_solution()
            region = None
            continue
        if region is None:
            out.append(line)
            public.append(line.strip())
            if line.strip().startswith(STUB_PREFIX):
                fail(lineno, f"{STUB_PREFIX!r} outside a solution region")
            continue
        # inside a region
        if line.strip().startswith(STUB_PREFIX):
            if not stub_allowed or ctype != "code":
                fail(lineno, f"{STUB_PREFIX!r} must be the first line(s) right after "
                             f"{BEGIN_SOLUTION!r} in a code cell")
            else:
                # drop the one space after the colon; deeper indentation is the stub's own
                rest = line.strip()[len(STUB_PREFIX):]
                code = (rest[1:] if rest.startswith(" ") else rest).rstrip()
                if not code.strip():
                    fail(lineno, f"empty {STUB_PREFIX!r} line")
                stub.append(code)
            continue
        stub_allowed = False
        secret.append((lineno, line))

    if region is not None:
        fail(region_start, f"{region!r} is never closed")
        if region == BEGIN_SOLUTION:
            close_solution()

    if is_solution and not found_solution and ctype in ("code", "markdown"):
        # nbgrader replaces a solution cell without markers as a whole
        secret = [(i, line) for i, line in enumerate(lines, start=1)]
        public = []
        out = list(CODE_STUB) if ctype == "code" else [TEXT_STUB]
    if len(out) != len(lines) or out != lines:
        while out and not out[-1].strip():
            out.pop()
    return _CellResult(out, secret, public)


def _lock(cell) -> None:
    """nbgrader's LockCells: check and read-only cells locked, solution cells undeletable."""
    meta = _nbgrader(cell)
    if meta.get("solution", False):
        cell.metadata["deletable"] = False
    elif meta.get("grade", False) or meta.get("locked", False):
        cell.metadata["deletable"] = False
        cell.metadata["editable"] = False


def release_notebook(nb: nbformat.NotebookNode, *, name: str = "<notebook>"
                     ) -> nbformat.NotebookNode:
    """Return the student version of a master notebook (the master is not modified).

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The master, nbformat 4 (as returned by ``nbformat.read(path, as_version=4)``).
    name : str
        Used in error messages (the master's file name).

    Returns
    -------
    nbformat.NotebookNode
        Solutions replaced by stubs, hidden tests removed, outputs and execution counts
        cleared, check cells locked, everything else (including nbgrader metadata) kept.

    Raises
    ------
    ReleaseError
        Listing every broken rule (see the module docstring), each with the notebook,
        the cell index (0-based), the cell id and the line (1-based).
    """
    if not isinstance(nb, dict) or "cells" not in nb:
        raise ValueError(f"`nb` must be an nbformat notebook, got {type(nb).__name__}")
    if nb.get("nbformat") != 4:
        raise ValueError(f"`nb` must be nbformat 4, found nbformat {nb.get('nbformat')}")
    student = copy.deepcopy(nb)
    problems: list[Problem] = []
    results = []
    for i, cell in enumerate(student.cells):
        res = _release_cell(cell, i, name, problems)
        results.append(res)
        cell.source = "\n".join(res.lines)
        if cell.get("cell_type") == "code":
            cell.outputs = []
            cell.execution_count = None
        elif cell.get("metadata", {}).get("nbgrader", {}).get("solution"):
            cell.pop("attachments", None)             # an attached image can be an answer too
        cell.metadata.pop("execution", None)          # nbclient timing records
        cell.metadata.pop("collapsed", None)
        cell.metadata.pop("scrolled", None)
        _lock(cell)
    student.metadata.pop("widgets", None)             # saved widget state
    problems.extend(_metadata_problems(nb, name))
    problems.extend(_leaks(student, results, name))
    for i, cell in enumerate(student.cells):          # belt and braces
        for lineno, line in enumerate(cell.source.split("\n"), start=1):
            if _marker(line) is not None and not any(
                    p.cell == i for p in problems):
                problems.append(Problem(name, i, lineno, f"marker {line.strip()!r} left in "
                                        "the student notebook", cell.get("id")))
    if problems:
        raise ReleaseError(problems)
    return student


def _metadata_problems(nb, name: str) -> list[Problem]:
    """nbgrader's own requirements, so the master also works as nbgrader source."""
    problems = []
    seen: dict[str, int] = {}
    for i, cell in enumerate(nb.cells):
        meta = _nbgrader(cell)
        if not any(meta.get(k, False) for k in ("solution", "grade", "locked", "task")):
            continue
        gid = meta.get("grade_id")
        if not gid:
            problems.append(Problem(name, i, 0, "nbgrader cell without a grade_id",
                                    cell.get("id")))
        elif gid in seen:
            problems.append(Problem(name, i, 0, f"duplicate nbgrader grade_id {gid!r} (also "
                                    f"cell {seen[gid]})", cell.get("id")))
        else:
            seen[gid] = i
        if meta.get("grade", False):
            points = meta.get("points")
            if not isinstance(points, (int, float)) or isinstance(points, bool) or points < 0:
                problems.append(Problem(name, i, 0, "nbgrader grade cell needs \"points\" >= 0, "
                                        f"found {points!r}", cell.get("id")))
    return problems


def _leaks(student, results: list[_CellResult], name: str) -> list[Problem]:
    """Non-trivial solution / hidden-test lines that appear verbatim in the student version."""
    public = {s for r in results for s in r.public}
    secret: dict[str, tuple[int, int]] = {}
    for ci, r in enumerate(results):
        for lineno, line in r.secret:
            s = line.strip()
            if not trivial_line(s) and s not in public:
                secret.setdefault(s, (ci, lineno))
    problems = []
    if not secret:
        return problems
    for ci, cell in enumerate(student.cells):
        for lineno, line in enumerate(cell.source.split("\n"), start=1):
            s = line.strip()
            if s in secret:
                mc, ml = secret[s]
                problems.append(Problem(
                    name, ci, lineno,
                    f"solution text leaks into the student notebook: {s!r} (from the region "
                    f"in master cell {mc}, line {ml})", cell.get("id")))
    return problems


# --------------------------------------------------------------------------- a folder


def notebook_text(nb: nbformat.NotebookNode) -> str:
    """The exact text :func:`nbformat.write` writes for ``nb`` (used to compare files)."""
    text = nbformat.writes(nb)
    return text if text.endswith("\n") else text + "\n"


@dataclass
class ReleaseReport:
    """What :func:`release` did (or, with ``check=True``, would do).

    Attributes
    ----------
    source, dest : Path
    notebooks : list of Path
        Every student notebook (in ``dest``) released from a master.
    changed : list of Path
        Student notebooks whose content differs from what was on disk (written, unless
        ``check``).
    missing : list of Path
        Student notebooks that did not exist (written, unless ``check``).
    extra : list of Path
        ``NN_*.ipynb`` files in ``dest`` without a master (deleted, unless ``check``).
    check : bool
    """

    source: Path
    dest: Path
    notebooks: list[Path] = field(default_factory=list)
    changed: list[Path] = field(default_factory=list)
    missing: list[Path] = field(default_factory=list)
    extra: list[Path] = field(default_factory=list)
    check: bool = False

    @property
    def drift(self) -> bool:
        """True if ``dest`` did not (before this call) equal the release of ``source``."""
        return bool(self.changed or self.missing or self.extra)

    def text(self) -> str:
        lines = []
        if self.check:
            for p in self.changed:
                lines.append(f"drift: {p} differs from the release of its master")
            for p in self.missing:
                lines.append(f"missing: {p} (no student version of its master)")
            for p in self.extra:
                lines.append(f"extra: {p} has no master in {self.source}")
            if self.drift:
                lines.append(f"{self.dest} is out of date: run `koopedu release --source "
                             f"{self.source} --dest {self.dest}`")
            else:
                lines.append(f"{self.dest} is up to date with {self.source} "
                             f"({len(self.notebooks)} notebooks)")
        else:
            for p in self.missing + self.changed:
                lines.append(f"wrote {p}")
            for p in self.extra:
                lines.append(f"removed {p} (no master)")
            lines.append(f"released {len(self.notebooks)} notebooks from {self.source} to "
                         f"{self.dest} ({len(self.missing) + len(self.changed)} written)")
        return "\n".join(lines)


def release(source: str | os.PathLike = "solutions", dest: str | os.PathLike = "notebooks",
            check: bool = False) -> ReleaseReport:
    """Release every master ``source/NN_*.ipynb`` to ``dest/NN_*.ipynb``.

    Parameters
    ----------
    source : path
        Folder of masters.
    dest : path
        Folder of student notebooks (created if needed).
    check : bool
        Write nothing; report whether ``dest`` equals the release of ``source``
        (``report.drift``).

    Returns
    -------
    ReleaseReport

    Raises
    ------
    ValueError
        If ``source`` is not a folder or holds no masters.
    ReleaseError
        If any master breaks a release rule (all masters are checked before anything
        is written, so a failed release leaves ``dest`` untouched).
    """
    src, dst = Path(source), Path(dest)
    if not src.is_dir():
        raise ValueError(f"`source` must be a folder of master notebooks, found {src}")
    masters = sorted(src.glob(MASTER_PATTERN))
    if not masters:
        raise ValueError(f"`source` {src} holds no master notebooks ({MASTER_PATTERN})")
    report = ReleaseReport(src, dst, check=bool(check))
    texts: dict[Path, str] = {}
    problems: list[Problem] = []
    for path in masters:
        nb = nbformat.read(path, as_version=4)
        try:
            student = release_notebook(nb, name=str(path))
        except ReleaseError as err:
            problems.extend(err.problems)
            continue
        texts[dst / path.name] = notebook_text(student)
    if problems:
        raise ReleaseError(problems)
    for target, text in texts.items():
        report.notebooks.append(target)
        if not target.exists():
            report.missing.append(target)
        elif target.read_text(encoding="utf-8") != text:
            report.changed.append(target)
    if dst.is_dir():
        report.extra = sorted(p for p in dst.glob(MASTER_PATTERN) if p not in texts)
    if not check:
        dst.mkdir(parents=True, exist_ok=True)
        for target in report.missing + report.changed:
            nbformat.write(nbformat.reads(texts[target], as_version=4), target)
        for p in report.extra:
            p.unlink()
    return report


# --------------------------------------------------------------------------- grading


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


# --------------------------------------------------------------------------- lab


def _find_notebooks(folder: str | None) -> Path:
    if folder is not None:
        path = Path(folder)
        if not path.is_dir():
            raise ValueError(f"`--dir` {path} is not a folder")
        return path
    for path in (Path.cwd() / "notebooks", Path(__file__).resolve().parents[1] / "notebooks"):
        if path.is_dir() and any(path.glob(MASTER_PATTERN)):
            return path
    raise ValueError("no notebooks/ folder found here or next to the koopedu package; "
                     "run from a clone of the course repository or pass --dir")


# --------------------------------------------------------------------------- CLI


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="koopedu", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("release", help="generate notebooks/ from solutions/")
    r.add_argument("--source", default="solutions", help="folder of masters (solutions)")
    r.add_argument("--dest", default="notebooks", help="folder of student notebooks (notebooks)")
    r.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 if dest differs from the release of source")
    g = sub.add_parser("grade", help="run a learner's notebook with the master's hidden tests")
    g.add_argument("submission", help="the learner's notebook")
    g.add_argument("--master", default=None,
                   help="the master (default: solutions/<same file name>)")
    g.add_argument("--timeout", type=int, default=600, help="seconds per cell (600)")
    g.add_argument("--output", default=None, help="write the executed notebook here")
    lab = sub.add_parser("lab", help="open the course notebooks in JupyterLab")
    lab.add_argument("--dir", default=None, help="folder to open (default: notebooks/)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``koopedu`` console script; returns the exit status.

    0 on success; 1 if a release fails or ``--check`` finds drift; 2 on a usage error
    (missing folder, no masters, JupyterLab not installed).
    """
    args = _parser().parse_args(argv)
    try:
        if args.command == "release":
            report = release(args.source, args.dest, check=args.check)
            print(report.text())
            return 1 if (args.check and report.drift) else 0
        if args.command == "grade":
            master = args.master or str(Path("solutions") / Path(args.submission).name)
            if not Path(master).is_file():
                raise ValueError(f"`--master` {master} not found")
            result = grade(args.submission, master, timeout=args.timeout, output=args.output)
            print(result.text())
            return 0
        if args.command == "lab":
            folder = _find_notebooks(args.dir)
            try:
                import jupyterlab  # noqa: F401
            except ImportError:
                print("koopedu: JupyterLab is not installed; run "
                      "`pip install -e '.[lab]'`", file=sys.stderr)
                return 2
            return subprocess.call([sys.executable, "-m", "jupyterlab", str(folder)])
    except ReleaseError as err:
        print(f"koopedu: {err}", file=sys.stderr)
        return 1
    except (ValueError, OSError, RuntimeError) as err:
        print(f"koopedu: {err}", file=sys.stderr)
        return 2
    return 2  # pragma: no cover - argparse requires a command


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
