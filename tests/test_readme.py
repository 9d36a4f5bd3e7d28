"""The README's promises: its library example runs and prints what the README says, its
quick start is two commands, its course map matches solutions/, and its links resolve."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from koopedu.course import MASTER_PATTERN

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
DOCS = [ROOT / "README.md", *sorted((ROOT / "course").glob("*.md"))]


def section(text: str, title: str) -> str:
    start = text.index(f"## {title}")
    end = text.find("\n## ", start + 1)
    return text[start:] if end < 0 else text[start:end]


def blocks(text: str, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)


def test_library_example_prints_what_the_readme_says():
    part = section(README, "The library in 30 seconds")
    (code,), (expected,) = blocks(part, "python"), blocks(part, "text")
    env = dict(os.environ, MPLBACKEND="Agg")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, cwd=ROOT, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout == expected


def test_quick_start_is_two_commands():
    cmds = blocks(section(README, "Quick start"), "bash")
    assert len(cmds) == 2 and all(len(c.strip().splitlines()) == 1 for c in cmds)
    assert "jupyter lab notebooks/" in cmds[0] and '".[lab]"' in cmds[0]
    assert cmds[1].strip() == "bash .ci/run"
    assert (ROOT / ".ci" / "run").is_file()


def test_course_map_lists_every_unit():
    masters = sorted((ROOT / "solutions").glob(MASTER_PATTERN))
    if not masters:
        pytest.skip("solutions/ has no masters yet")
    table = section(README, "Course map")
    for path in masters:
        assert f"(notebooks/{path.name})" in table, f"{path.name} missing from the course map"


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(doc):
    text = doc.read_text(encoding="utf-8")
    text = re.sub(r"```.*?```", "", text, flags=re.S)        # not in code blocks
    missing = []
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if re.match(r"[a-z]+://|mailto:", target):
            continue
        if not (doc.parent / target).exists():
            missing.append(target)
    assert not missing, f"{doc.relative_to(ROOT)} links to missing files: {missing}"
