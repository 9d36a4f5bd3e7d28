"""What a learner installs holds no answer (issue 15, item 2; course/releasing.md, "Assign").

The handout is the wheel of the package and the student notebooks. The wheel is built
here, from a copy of the package, as an instructor builds it (``pip wheel . --no-deps``),
and read:

- no master, notebook or test is in it, and the stored expected values of every unit whose
  checks use them are;
- no line of a hidden test of any master appears in any of its files;
- no line of a master's solution appears in its course tooling (``koopedu/course/``; the
  library itself may hold the routine an exercise rebuilds: the learner may read it);
- every fallback the checks hand out (``checks.unitNN.reference(name)``) is the library's
  routine, or an adaptor whose body is one ``return`` calling it.
"""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import nbformat
import pytest

from koopedu.course import MASTER_PATTERN
from koopedu.course.markers import trivial_line

ROOT = Path(__file__).resolve().parents[1]
MASTERS = sorted((ROOT / "solutions").glob(MASTER_PATTERN))
REGION = {"hidden": re.compile(r"### BEGIN HIDDEN TESTS\n(.*?)### END HIDDEN TESTS", re.S),
          "solution": re.compile(r"### BEGIN SOLUTION\n(.*?)### END SOLUTION", re.S)}


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> dict[str, str]:
    """``{path in the wheel: text}`` of the wheel built from a copy of the package."""
    src = tmp_path_factory.mktemp("src")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "koopedu", src / "koopedu",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps",
                    "--no-build-isolation", "--quiet", "-w", str(out)], check=True,
                   capture_output=True, text=True)
    (path,) = out.glob("koopedu-*.whl")
    with zipfile.ZipFile(path) as z:
        return {n: z.read(n).decode("utf-8", "replace") for n in z.namelist()}


def _lines(kind: str) -> dict[str, str]:
    """Non-trivial lines of every master's ``kind`` regions: ``{line: "notebook"}``, less
    those whose code the student notebook shows anyway (outside every region)."""
    out = {}
    for path in MASTERS:
        cells = [c for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code"]
        shown = "\n".join(REGION["hidden"].sub("", REGION["solution"].sub("", c.source))
                          for c in cells)
        for cell in cells:
            for block in REGION[kind].findall(cell.source):
                for line in block.splitlines():
                    text = line.strip()
                    code = text.removeprefix("return ").split("  #")[0].strip()
                    if len(text) >= 25 and not trivial_line(text) and code not in shown:
                        out.setdefault(text, path.name)
    return out


def test_the_wheel_holds_the_package_and_its_stored_values_only(wheel):
    files = [n for n in wheel if not n.startswith("koopedu-")]
    assert files and all(n.startswith("koopedu/") for n in files), sorted(
        n for n in files if not n.startswith("koopedu/"))
    assert not [n for n in files if n.endswith(".ipynb")]
    uses = {p.stem for p in (ROOT / "koopedu/course/checks").glob("unit*.py")
            if "Answer(" in p.read_text()}
    stored = {Path(n).stem for n in files if n.startswith("koopedu/course/checks/expected/")}
    assert uses and uses <= stored, f"units without their stored values: {uses - stored}"


def test_no_hidden_test_reaches_the_wheel(wheel):
    hidden = _lines("hidden")
    assert len(hidden) > 100
    found = [f"{where}: {line}" for line, where in hidden.items()
             for name, text in wheel.items() if name.endswith(".py") and line in text]
    assert not found, "hidden-test lines in the wheel:\n" + "\n".join(found[:20])


def test_no_solution_reaches_the_course_tooling(wheel):
    solution = _lines("solution")
    assert len(solution) > 100
    course = {n: t for n, t in wheel.items()
              if n.startswith("koopedu/course/") and n.endswith(".py")}
    found = [f"{where}: {line}  (in {name})" for line, where in solution.items()
             for name, text in course.items() if line in text]
    assert not found, "master solution lines in koopedu/course:\n" + "\n".join(found[:20])


def _decorated_reference(node) -> bool:
    return any(isinstance(d, ast.Call) and getattr(d.func, "id", "") == "reference_for"
               for d in node.decorator_list)


def test_every_fallback_is_the_library_or_a_one_line_adaptor(wheel):
    """A ``reference_for`` function in the checks is an adaptor of the library (its body:
    a docstring and one ``return``), never an implementation of the exercise."""
    seen = 0
    for name, text in wheel.items():
        if not (name.startswith("koopedu/course/checks/") and name.endswith(".py")):
            continue
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and _decorated_reference(node):
                seen += 1
                body = [s for s in node.body if not (isinstance(s, ast.Expr)
                                                     and isinstance(s.value, ast.Constant))]
                assert isinstance(node, ast.FunctionDef) and len(body) == 1 and isinstance(
                    body[0], ast.Return), (f"{name}: {node.name} is not a one-line adaptor "
                                           "of the library")
    from koopedu.course import checks

    for unit in ("unit00", "unit01", "unit01b", "unit02", "unit04"):
        table = getattr(getattr(checks, unit), "reference", None)
        if table is None:
            continue
        for exercise in table.__closure__[0].cell_contents:
            fn = table(exercise)
            module = getattr(fn, "__module__", "")
            assert module.startswith("koopedu"), (unit, exercise, module)
