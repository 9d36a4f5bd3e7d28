"""Student notebooks carry the metadata JupyterLab 4 writes, so opening one does not mark
it modified.

Measured in headless Chromium with JupyterLab 4 (tests/test_browser.py repeats it on the
real notebooks): a notebook whose ``language_info`` is only ``{"name": "python"}`` gets
the dirty mark on its tab as soon as the kernel reports its language; one with the
kernel's full ``language_info`` (including ``version``) stays clean. The ``version`` is
the learner's Python, so the release writes the master's if it has one, else the
releasing interpreter's, and ``release(check=True)`` ignores it.
"""

from __future__ import annotations

import json
import platform

import nbformat
from nbformat.v4 import new_code_cell, new_notebook

from koopedu.course import release, release_notebook
from koopedu.course.releasing import LAB_KERNELSPEC, LAB_LANGUAGE_INFO


def _master(language_info=None):
    nb = new_notebook(cells=[new_code_cell("x = 1")])
    nb.cells[0]["id"] = "cell-0"
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    nb.metadata["language_info"] = language_info or {"name": "python"}
    return nb


def test_release_writes_the_kernels_language_info_and_kernelspec():
    student = release_notebook(_master())
    info = student.metadata["language_info"]
    assert info == {**LAB_LANGUAGE_INFO, "version": platform.python_version()}
    assert info["codemirror_mode"] == {"name": "ipython", "version": 3}
    assert info["pygments_lexer"] == "ipython3" and info["mimetype"] == "text/x-python"
    assert student.metadata["kernelspec"] == LAB_KERNELSPEC
    assert student.nbformat == 4 and student.nbformat_minor >= 5
    nbformat.validate(student)


def test_release_keeps_the_masters_python_version():
    master = _master({"name": "python", "version": "3.12.1"})
    assert release_notebook(master).metadata["language_info"]["version"] == "3.12.1"


def test_check_ignores_only_the_python_version(tmp_path):
    src, dst = tmp_path / "solutions", tmp_path / "notebooks"
    src.mkdir()
    nbformat.write(_master(), src / "00_a.ipynb")
    release(src, dst)
    on_disk = json.loads((dst / "00_a.ipynb").read_text())
    on_disk["metadata"]["language_info"]["version"] = "3.9.0"   # released on another Python
    (dst / "00_a.ipynb").write_text(json.dumps(on_disk, indent=1) + "\n")
    assert not release(src, dst, check=True).drift
    on_disk["metadata"]["language_info"]["pygments_lexer"] = "python"
    (dst / "00_a.ipynb").write_text(json.dumps(on_disk, indent=1) + "\n")
    assert release(src, dst, check=True).drift
