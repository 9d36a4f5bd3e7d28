"""Helpers of the real-browser tests: headless Chromium (Debian's ``chromium``, driven by
the ``playwright`` Python package with ``executable_path``; playwright's own browser
download is never used) and a JupyterLab server on a free local port with a token.

``chromium_or_skip()`` says in one line why the browser tests cannot run (no playwright,
no /usr/bin/chromium), so the rest of the suite still runs.
"""

from __future__ import annotations

import os
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from contextlib import contextmanager
from pathlib import Path

import pytest

CHROMIUM = os.environ.get("KOOPEDU_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def chromium_or_skip():
    """Return playwright's ``sync_playwright`` or skip with the one reason it is missing."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("browser test skipped: the playwright package is not installed "
                    "(pip install -e '.[browser]')")
    if not (Path(CHROMIUM).is_file() and os.access(CHROMIUM, os.X_OK)):
        pytest.skip(f"browser test skipped: no Chromium at {CHROMIUM} "
                    "(apt-get install chromium; .ci/run does it when it can)")
    return sync_playwright


@contextmanager
def chromium(viewport=(1400, 1000)):
    """A fresh headless Chromium (its own user-data dir) as a playwright browser context."""
    sync_playwright = chromium_or_skip()
    with tempfile.TemporaryDirectory(prefix="koopedu-chromium-") as profile, \
            sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, args=ARGS, headless=True,
            viewport={"width": viewport[0], "height": viewport[1]})
        try:
            yield ctx
        finally:
            ctx.close()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Lab:
    """A JupyterLab server over a copy of the student notebooks (the repository's files
    are never touched: Run All and saving happen in the copy)."""

    def __init__(self, notebooks: Path, workdir: Path):
        self.root = workdir / "lab"
        shutil.copytree(notebooks, self.root)
        self.port, self.token = free_port(), secrets.token_hex(16)
        self.url = f"http://127.0.0.1:{self.port}"
        env = dict(os.environ)
        env.pop("MPLBACKEND", None)                 # the kernel's inline backend
        env["JUPYTER_CONFIG_DIR"] = str(workdir / "jupyter-config")   # no user settings
        env["JUPYTERLAB_WORKSPACES_DIR"] = str(workdir / "workspaces")
        self.log = open(workdir / "jupyterlab.log", "w")   # noqa: SIM115 - closed in stop()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "jupyterlab", "--no-browser", f"--port={self.port}",
             "--ServerApp.ip=127.0.0.1", f"--IdentityProvider.token={self.token}",
             f"--ServerApp.root_dir={self.root}", "--ServerApp.allow_root=True",
             "--LabApp.news_url=None",
             "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate"],
            stdout=self.log, stderr=subprocess.STDOUT, env=env)
        self._wait()

    def _wait(self, timeout: float = 90.0) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"JupyterLab exited ({self.proc.returncode}); see "
                                   f"{self.log.name}")
            try:
                with urllib.request.urlopen(f"{self.url}/api/status?token={self.token}",
                                            timeout=2):
                    return
            except OSError:
                time.sleep(0.5)
        raise RuntimeError(f"JupyterLab did not answer within {timeout} s")

    def notebook_url(self, name: str) -> str:
        return f"{self.url}/lab/tree/{name}?token={self.token}&reset"

    def stop(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.log.close()


def solution_text(master_cell_source: str) -> str:
    """A master cell with its solution markers removed: the code a learner would type."""
    keep = [line for line in master_cell_source.split("\n")
            if line.strip() not in ("### BEGIN SOLUTION", "### END SOLUTION")
            and not line.strip().startswith("### STUB:")]
    return "\n".join(keep)
