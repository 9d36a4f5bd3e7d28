"""The ``koopedu`` command (console script and ``python -m koopedu.course``)::

    koopedu release [--source solutions] [--dest notebooks] [--check]
    koopedu grade notebooks/03_pendulum_prediction.ipynb [--master solutions/03_...]
    koopedu lab [--dir notebooks]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

from .grading import grade
from .markers import MASTER_PATTERN, ReleaseError
from .releasing import release

__all__ = ["main"]

# koopedu/course/cli.py -> the repository that holds koopedu/ (and, in a clone, notebooks/)
_REPOSITORY = Path(__file__).resolve().parents[2]


def _find_notebooks(folder: str | None) -> Path:
    if folder is not None:
        path = Path(folder)
        if not path.is_dir():
            raise ValueError(f"`--dir` {path} is not a folder")
        return path
    for path in (Path.cwd() / "notebooks", _REPOSITORY / "notebooks"):
        if path.is_dir() and any(path.glob(MASTER_PATTERN)):
            return path
    raise ValueError("no notebooks/ folder found here or next to the koopedu package; "
                     "run from a clone of the course repository or pass --dir")


# --------------------------------------------------------------------------- CLI


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="koopedu", description="Course tooling: release student notebooks, grade, open the course.")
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
