"""The student notebooks in a real browser: JupyterLab 4 in headless Chromium.

What a learner does, through the UI: open each notebook (it must not be marked modified),
Run All from the Run menu, and look: no error output, every figure rendered, every
animation showing a frame without a click, an explorer (ipywidgets slider) that responds,
an animation that plays on the first click, and an exercise typed into the editor whose
check then passes.

Run All goes through the ``KOOPEDU_BROWSER_RUN`` fastest notebooks (default 2, by the
execution times the book build recorded, else the first units; ``all`` for every one);
the others are opened and checked for the modified mark only. Timings go to the test
report ("timings" section). Screenshots are left in the test's temporary folder.
"""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path

import nbformat
import pytest
from _browser import Lab, chromium, chromium_or_skip, solution_text

from koopedu.course.markers import MASTER_PATTERN

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob(MASTER_PATTERN))
EXECUTED = ROOT / "book" / "_build" / "executed"

IDLE = """() => {
  const i = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden) .jp-Notebook-ExecutionIndicator');
  const busy = [...document.querySelectorAll('.jp-NotebookPanel:not(.lm-mod-hidden) .jp-InputPrompt')]
      .some(e => e.textContent.includes('*'));
  return i !== null && i.getAttribute('data-status') === 'idle' && !busy;
}"""


def _seconds(path: Path) -> float:
    """Execution time of a notebook from the book's executed copy (inf if unknown)."""
    cached = EXECUTED / path.name
    if not cached.exists():
        return float("inf")
    total = 0.0
    from datetime import datetime
    for cell in nbformat.read(cached, as_version=4).cells:
        ex = cell.get("metadata", {}).get("execution", {})
        try:
            t0 = datetime.fromisoformat(ex["iopub.execute_input"].replace("Z", "+00:00"))
            t1 = datetime.fromisoformat(ex["shell.execute_reply"].replace("Z", "+00:00"))
        except (KeyError, ValueError):
            continue
        total += (t1 - t0).total_seconds()
    return total


def _to_run() -> list[Path]:
    choice = os.environ.get("KOOPEDU_BROWSER_RUN", "2")
    if choice == "all":
        return NOTEBOOKS
    ranked = sorted(NOTEBOOKS, key=lambda p: (_seconds(p), p.name))
    return sorted(ranked[: int(choice)])


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    chromium_or_skip()
    pytest.importorskip("jupyterlab")
    workdir = tmp_path_factory.mktemp("lab")
    start = time.perf_counter()
    server = Lab(ROOT / "notebooks", workdir)
    server.started = time.perf_counter() - start
    yield server
    server.stop()


@pytest.fixture(scope="module")
def browser():
    with chromium() as ctx:
        yield ctx


def _open(browser, lab, name):
    page = browser.new_page()
    external = []
    page.on("request", lambda r: external.append(r.url)
            if not r.url.startswith((lab.url, "data:", "blob:")) else None)
    page.goto(lab.notebook_url(name))
    page.wait_for_selector(".jp-NotebookPanel .jp-Cell", timeout=90_000)
    page.wait_for_function(IDLE, timeout=90_000)
    page.wait_for_timeout(2500)        # the kernel_info reply updates the metadata
    return page, external


def _dirty(page) -> bool:
    tab = page.locator(".lm-TabBar-tab.jp-mod-current").first
    return "jp-mod-dirty" in (tab.get_attribute("class") or "")


def _run_all(page, timeout_s=300):
    page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
    page.locator(".lm-Menu-itemLabel").get_by_text("Run All Cells", exact=True).click()
    page.wait_for_timeout(1000)
    page.wait_for_function(IDLE, timeout=timeout_s * 1000)


def _save(page, lab, name) -> nbformat.NotebookNode:
    page.keyboard.press("Control+s")
    page.wait_for_function("() => !document.querySelector('.lm-TabBar-tab.jp-mod-current')"
                           ".classList.contains('jp-mod-dirty')", timeout=30_000)
    return nbformat.read(lab.root / name, as_version=4)


def test_opening_a_notebook_does_not_mark_it_modified(lab, browser, record_property):
    start = time.perf_counter()
    dirty, external, other_python = [], [], []
    for path in NOTEBOOKS:
        version = nbformat.read(path, as_version=4).metadata.get(
            "language_info", {}).get("version")
        page, ext = _open(browser, lab, path.name)
        if version != platform.python_version():
            other_python.append(path.name)   # JupyterLab rightly writes this kernel's
        elif _dirty(page):
            dirty.append(path.name)
        external += ext
        page.close()
    record_property("timing", f"browser: JupyterLab up in {lab.started:.1f} s; opened "
                    f"{len(NOTEBOOKS)} notebooks in {time.perf_counter() - start:.1f} s")
    assert not dirty, f"opening marks these notebooks modified: {dirty}"
    assert not external, f"requests outside the local server: {sorted(set(external))}"
    if other_python:
        pytest.skip(f"released on another Python than this kernel's "
                    f"{platform.python_version()}, so JupyterLab updates their version: "
                    f"{other_python}")


@pytest.mark.parametrize("path", _to_run(), ids=lambda p: p.stem)
def test_run_all_in_jupyterlab(lab, browser, path, tmp_path, record_property):
    page, external = _open(browser, lab, path.name)
    start = time.perf_counter()
    _run_all(page)
    seconds = time.perf_counter() - start
    record_property("timing", f"browser: Run All {path.name} in {seconds:.1f} s")
    record_property("notebook", (f"browser/{path.name}", seconds))
    # every figure and animation frame is drawn (scrolled into view, as a reader would)
    shown = page.evaluate("""async () => {
      const out = [];
      for (const img of document.querySelectorAll('.jp-NotebookPanel:not(.lm-mod-hidden) .jp-OutputArea-output img')) {
        img.scrollIntoView({block: 'center'});
        await new Promise(r => setTimeout(r, 150));
        out.push({anim: img.id.startsWith('_anim_img'), w: img.naturalWidth,
                  h: img.getBoundingClientRect().height});
      }
      return out;
    }""")
    anims = page.locator("img[id^='_anim_img']")
    played = []
    for k in range(anims.count()):                 # the first click on Play plays
        img = anims.nth(k)
        img.scroll_into_view_if_needed()
        page.screenshot(path=str(tmp_path / f"{path.stem}_animation{k}.png"))
        first = img.get_attribute("src")
        player = img.locator("xpath=ancestor::div[contains(@class,'animation')][1]")
        player.locator("button[title='Play']").click()
        page.wait_for_timeout(800)
        played.append(img.evaluate("i => i.src") != first)
    page.screenshot(path=str(tmp_path / f"{path.stem}_end.png"))
    saved = _save(page, lab, path.name)
    page.close()
    errors = [(i, o.get("ename"), o.get("evalue")) for i, c in enumerate(saved.cells)
              if c.cell_type == "code" for o in c.get("outputs", [])
              if o.output_type == "error"]
    assert not errors, f"{path.name}: error outputs after Run All: {errors}"
    n_png = sum("image/png" in o.get("data", {}) for c in saved.cells
                if c.cell_type == "code" for o in c.get("outputs", []))
    assert n_png == sum(not s["anim"] for s in shown), \
        f"{path.name}: {n_png} figures saved, {len(shown)} images on the page"
    assert all(played), f"{path.name}: an animation did not move on the first Play click"
    blank = [s for s in shown if s["w"] == 0 or s["h"] < 10]
    assert not blank, f"{path.name}: images not drawn (0 px): {blank}"
    assert not external, f"{path.name}: requests outside the local server: {external}"


def _exercise():
    """The first code exercise of the course with a check cell right after it."""
    for path in NOTEBOOKS:
        master = nbformat.read(ROOT / "solutions" / path.name, as_version=4)
        for i, cell in enumerate(master.cells[:-1]):
            meta = cell.metadata.get("nbgrader", {})
            nxt = master.cells[i + 1].metadata.get("nbgrader", {})
            if cell.cell_type == "code" and meta.get("solution") and nxt.get("grade") \
                    and "### BEGIN SOLUTION" in cell.source:
                return path, i, solution_text(cell.source)
    return None


def test_an_exercise_typed_into_the_editor_passes_its_check(lab, browser, record_property):
    found = _exercise()
    if found is None:
        pytest.skip("no code exercise with a check cell in the course")
    path, index, solution = found
    page, _ = _open(browser, lab, path.name)
    start = time.perf_counter()
    _run_all(page)
    cells = page.locator(".jp-NotebookPanel:not(.lm-mod-hidden) .jp-Notebook .jp-Cell")
    stub, check = cells.nth(index), cells.nth(index + 1)
    stub.scroll_into_view_if_needed()
    stub.locator(".cm-content").click()
    page.keyboard.press("Control+a")
    page.keyboard.press("Delete")
    page.keyboard.insert_text(solution)           # as pasted: no auto-indent on top
    page.keyboard.press("Shift+Enter")            # run the exercise, move to its check
    page.wait_for_function(IDLE, timeout=60_000)
    check.scroll_into_view_if_needed()
    page.keyboard.press("Shift+Enter")            # run the check
    page.wait_for_timeout(500)
    page.wait_for_function(IDLE, timeout=60_000)
    text = check.locator(".jp-OutputArea").inner_text()
    record_property("timing", f"browser: exercise in {path.name} typed, run and checked "
                    f"in {time.perf_counter() - start:.1f} s (with Run All)")
    page.close()
    assert "public checks passed" in text, text
    assert "[FAIL]" not in text, text


def _explorer():
    for path in NOTEBOOKS:
        text = path.read_text(encoding="utf-8")
        if "ipywidgets" in text or "interact(" in text or "explorer" in text.lower():
            return path
    return None


def test_an_explorer_responds_to_a_slider(lab, browser):
    path = _explorer()
    if path is None:
        pytest.skip("no notebook has an explorer (ipywidgets) yet")
    pytest.importorskip("ipywidgets")
    page, _ = _open(browser, lab, path.name)
    _run_all(page)
    handle = page.locator(".jp-OutputArea-output .widget-slider .noUi-handle, "
                          ".jp-OutputArea-output .widget-slider input[type=range]").first
    if handle.count() == 0:
        page.close()
        pytest.fail(f"{path.name} mentions an explorer but shows no ipywidgets slider")
    handle.scroll_into_view_if_needed()
    area = handle.locator("xpath=ancestor::div[contains(@class,'jp-OutputArea')][1]")
    before = area.inner_html()
    handle.focus()
    for _ in range(3):
        page.keyboard.press("ArrowRight")
    page.wait_for_timeout(500)
    page.wait_for_function(IDLE, timeout=60_000)
    page.wait_for_timeout(1000)
    after = area.inner_html()
    page.close()
    assert after != before, f"{path.name}: the explorer's output did not change"
