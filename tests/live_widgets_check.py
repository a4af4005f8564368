"""Real-browser check of the live notebooks: JupyterLab + Chromium, as a reader runs them.

What it does (run by ``.ci/run``; about a minute):

1. copies ``notebooks/`` to a temporary folder (JupyterLab autosaves what it opens; the
   tracked notebooks are never touched) and starts JupyterLab there on 127.0.0.1 with a
   random token and port;
2. opens the Chapter 5 notebook in headless Debian Chromium (selenium + chromium-driver)
   and checks that, before anything runs, no "Error displaying widget" shows;
3. runs the design explorer's cell (``--run-all``: every cell, as *Run All* does; the book
   build executes the whole notebook anyway), waits for the explorer, moves its ``observer a_o`` slider with
   the keyboard several times (one warm-up move, then seven counted) and, after each move, waits
   until the figure below the slider is a different image; reports the update latency (key press
   to new image);
4. fails when the figure does not change, when a widget error or a Python traceback shows
   in the page, or when the median latency exceeds its bound: ``--quiet-latency`` (0.3 s) on a
   quiet machine (load average at most one per core), ``--max-latency`` (1.0 s) times the load
   per core on a busier one (``benchmarks/bench_widgets.py`` measures the kernel side of every
   control, CPU time included);
5. saves the notebook from JupyterLab, as a reader does, in a git repository of the copy that has
   the nbstripout filter of README "Tests": fails if ``git status`` shows a change, if the reader's
   outputs were not kept in the file, or if the notebook's execution key changed;
6. stops the server (by its PID) and the browser, whatever happened.

``--controls [NOTEBOOK ...]`` runs the controls check instead: each widget notebook (Chapters 4, 5
and 6.2; default all three) run whole (Run All) in JupyterLab, every control of its widget moved
once, each move waited for until the figure is redrawn, then every other page of Chapters 4, 5, 6.1
and 6.2 run whole, each notebook saved after its run (git status clean, as in 5. above); it fails on
an error output, a widget error, a traceback, a control that does
not answer, or a Chapter 4 or 5 median latency over its bound (kernel side, as the widget's busy
line reports it: 0.3 s on a quiet machine, 1 s times the load per core on a busy one), and prints
the kernel-side and browser-side latency of every control.

``--reading [NOTEBOOK ...]`` runs the reading check instead: every notebook with inline numbers
or MyST directives (default: all such notebooks), as an executed copy (outputs and evaluated inline
expressions of its current execution, ``tests/nbcache.py``), opened in JupyterLab with
jupyterlab-myst; it fails on raw MyST (``{eval}``, ``{glue``, ``:class:``, a directive fence), a
MyST error, a visible helper cell, or an inline number that does not show the value the book shows.

Usage: ``python tests/live_widgets_check.py [--notebook ch5_rounding_explorer.ipynb]
[--moves 5] [--max-latency 1.0] [--keep-open]``.  Needs ``chromium`` and
``chromium-driver`` (apt) and the pinned ``selenium`` and ``jupyterlab`` (requirements.txt).
"""
from __future__ import annotations

import argparse
import os
import secrets
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SLIDER = "observer a_o"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_lab(workdir: Path, port: int, token: str, log) -> subprocess.Popen:
    """JupyterLab on 127.0.0.1:port serving ``workdir``; returns the process."""
    cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", f"--port={port}",
           "--ServerApp.ip=127.0.0.1", f"--ServerApp.token={token}",
           f"--ServerApp.root_dir={workdir}", "--ServerApp.port_retries=0",
           "--LabApp.expose_app_in_browser=True", "--ServerApp.open_browser=False"]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.append("--allow-root")
    env = dict(os.environ, JUPYTER_CONFIG_DIR=str(workdir / ".jupyter"), TQDM_DISABLE="1")
    # every cell in the page (no windowing), so that the checks see the whole notebook
    settings = workdir / ".jupyter" / "lab" / "user-settings" / "@jupyterlab" / "notebook-extension"
    settings.mkdir(parents=True, exist_ok=True)
    (settings / "tracker.jupyterlab-settings").write_text('{"windowingMode": "none"}')
    env.pop("MPLBACKEND", None)
    proc = subprocess.Popen(cmd, cwd=workdir, stdout=log, stderr=subprocess.STDOUT, env=env,
                            start_new_session=True)
    url = f"http://127.0.0.1:{port}/api/status?token={token}"
    for _ in range(120):
        if proc.poll() is not None:
            raise RuntimeError(f"JupyterLab exited with code {proc.returncode}; see {log.name}")
        try:
            with urllib.request.urlopen(url, timeout=2) as r:
                if r.status == 200:
                    return proc
        except OSError:
            time.sleep(0.5)
    raise RuntimeError(f"JupyterLab did not answer on port {port} within 60 s; see {log.name}")


def stop(proc: subprocess.Popen | None) -> None:
    """Stop the JupyterLab process group we started (SIGTERM, then SIGKILL)."""
    if proc is None or proc.poll() is not None:
        return
    os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=5)


def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    opts = webdriver.ChromeOptions()
    opts.binary_location = shutil.which("chromium") or "/usr/bin/chromium"
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--window-size=1280,1000"):
        opts.add_argument(flag)
    driver = shutil.which("chromedriver") or "/usr/bin/chromedriver"
    return webdriver.Chrome(service=Service(driver), options=opts)


def _failure(exc, drv, shot: Path, state_script: str | None = None) -> list[str]:
    """The problems to report for an exception of a check: the exception, the page state (if
    ``state_script`` is given), and a screenshot written to ``shot``."""
    out = [f"{type(exc).__name__}: {exc}"]
    if drv is not None:
        try:
            if state_script:
                out.append("page state: " + str(drv.execute_script(state_script)))
            drv.save_screenshot(str(shot))
        except Exception:
            pass
    return out


def _shutdown(drv, lab, log) -> None:
    """Close the browser, stop JupyterLab and close its log, whatever happened."""
    if drv is not None:
        drv.quit()
    stop(lab)
    log.close()


def _wait(fn, timeout: float, what: str, poll: float = 0.02):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        val = fn()
        if val:
            return val
        time.sleep(poll)
    raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")


PAGE_ERRORS = """
const t = document.body.innerText;
const errs = [];
if (t.includes('Error displaying widget')) errs.push('Error displaying widget');
document.querySelectorAll('[data-mime-type="application/vnd.jupyter.stderr"]').forEach(e => {
  if (/Traceback|Error/.test(e.innerText)) errs.push(e.innerText.slice(0, 300)); });
document.querySelectorAll('.jp-RenderedText[data-mime-type*="error"]').forEach(e =>
  errs.push(e.innerText.slice(0, 300)));
return errs;
"""

FIND_SLIDER = """
const want = arguments[0];
for (const box of document.querySelectorAll('.widget-interact')) {
  for (const s of box.querySelectorAll('.widget-slider, .widget-hslider')) {
    const lab = s.querySelector('.widget-label');
    if (lab && lab.textContent.trim() === want) {
      if (arguments[1]) box.scrollIntoView({block: 'center'});
      const img = box.querySelector('.widget-output img, .jp-OutputArea img');
      const handle = s.querySelector('.noUi-handle, input[type=range], .ui-slider-handle');
      const read = s.querySelector('.widget-readout');
      return [handle, img ? img.src.length + ':' + img.src.slice(-64) : null,
              read ? read.textContent : null];
    }
  }
}
return null;
"""


DEBUG = """
return {interact: document.querySelectorAll('.widget-interact').length,
        labels: Array.from(document.querySelectorAll('.widget-label')).map(e => e.textContent).slice(0, 12),
        imgs: document.querySelectorAll('.jp-OutputArea img').length,
        busy: document.querySelectorAll('.jp-InputArea-prompt').length,
        prompts: Array.from(document.querySelectorAll('.jp-InputPrompt')).map(e => e.innerText).slice(-5)};
"""


RUN_CELLS_WITH = """
// run, in order, every code cell whose source contains arguments[0] (the widget's cell)
const nb = window.jupyterapp.shell.currentWidget.content;
const idx = [];
nb.widgets.forEach((c, i) => {
  if (c.model.type === 'code' && c.model.sharedModel.getSource().includes(arguments[0])) idx.push(i);
});
(async () => {
  for (const i of idx) {
    nb.activeCellIndex = i;
    await window.jupyterapp.commands.execute('notebook:run-cell');
  }
})();
return idx.length;
"""


def _git(cwd: Path, *args) -> str:
    return subprocess.run(["git", "-c", "user.name=live check", "-c", "user.email=live@localhost", *args],
                          cwd=cwd, capture_output=True, text=True, check=True, timeout=120).stdout


def _git_with_filter(folder: Path) -> None:
    """Make the copied notebooks a git repository of their own with the nbstripout filter that
    README "Tests" tells contributors to install, and commit them as stored."""
    _git(folder, "init", "-q")
    py = sys.executable
    _git(folder, "config", "filter.nbstripout.clean", f'"{py}" -m nbstripout --keep-id')
    _git(folder, "config", "filter.nbstripout.smudge", "cat")
    sys.path.insert(0, str(ROOT / "tools"))
    from strip_notebooks import FILTER_EXTRA_KEYS
    _git(folder, "config", "filter.nbstripout.extrakeys", FILTER_EXTRA_KEYS)
    shutil.copy(ROOT / ".gitattributes", folder / ".gitattributes")
    (folder / ".gitignore").write_text(".jupyter/\n.ipynb_checkpoints/\n*.log\n")
    _git(folder, "add", "-A")
    _git(folder, "commit", "-q", "-m", "stored notebooks")


def _save_and_compare(drv, folder: Path, notebook: str) -> list[str]:
    """Save the notebook from JupyterLab (as a reader does after Run All), then check that git sees
    no change, that the reader's outputs stayed in the file, and that the execution key is
    unchanged (the next test run reuses its executions)."""
    sys.path.insert(0, str(ROOT / "tests"))
    import nbcache
    import nbformat

    path = folder / notebook
    mtime = path.stat().st_mtime
    drv.execute_script("window.jupyterapp.commands.execute('docmanager:save')")
    _wait(lambda: path.stat().st_mtime != mtime, 60, "the notebook to be saved", poll=0.2)
    time.sleep(0.5)
    problems = []
    # git lists a file whose size changed as modified without running the clean filter (a known
    # limit of git filters; `git diff` shows nothing): what git would store is what `git add`
    # stages, so stage the reader's file (in this throwaway copy) and compare with the commit
    diff = subprocess.run(["git", "diff", "--quiet", "--", notebook], cwd=folder, timeout=120).returncode
    _git(folder, "add", "-u")
    status = _git(folder, "status", "--porcelain", "--", notebook).strip()
    if diff or status:
        problems.append(f"after Run All and Save, git sees a change (git diff exit {diff}): {status}")
    saved = nbformat.read(path, as_version=4)
    if not any(c.get("outputs") for c in saved.cells if c.cell_type == "code"):
        problems.append("the saved notebook kept none of the reader's outputs")
    committed = nbformat.reads(_git(folder, "show", f"HEAD:{notebook}"), as_version=4)
    if nbcache.inputs_key(nbcache.stripped(saved), "p") != nbcache.inputs_key(nbcache.stripped(committed), "p"):
        problems.append("saving changed the notebook's execution key: the next test run would execute it again")
    print(f"live: saved {notebook}; git status {'clean' if not status else 'CHANGED'}, "
          f"{sum(bool(c.get('outputs')) for c in saved.cells if c.cell_type == 'code')} cells with the "
          "reader's outputs kept in the file")
    return problems


def check(notebook: str, moves: int, max_latency: float, keep_open: bool = False,
          run_all: bool = False, quiet_latency: float = 0.3) -> int:
    from selenium.webdriver.common.keys import Keys
    work = Path(tempfile.mkdtemp(prefix="tuken-live-"))
    shutil.copytree(ROOT / "notebooks", work / "notebooks",
                    ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    before = (ROOT / "notebooks" / notebook).read_bytes()
    _git_with_filter(work / "notebooks")
    port, token = _free_port(), secrets.token_hex(16)
    log = open(work / "jupyterlab.log", "w")
    lab = drv = None
    problems: list[str] = []
    latencies: list[float] = []
    try:
        t0 = time.monotonic()
        lab = start_lab(work / "notebooks", port, token, log)
        drv = browser()
        drv.get(f"http://127.0.0.1:{port}/lab/tree/{notebook}?token={token}")
        _wait(lambda: drv.execute_script(
            "return window.jupyterapp && document.querySelector('.jp-Notebook .jp-Cell')"),
            120, "the notebook to open")
        _wait(lambda: drv.execute_script(
            "const s = document.querySelector('.jp-Notebook-ExecutionIndicator, "
            ".jp-KernelStatus'); return window.jupyterapp.shell.currentWidget"
            " && window.jupyterapp.shell.currentWidget.sessionContext"
            " && window.jupyterapp.shell.currentWidget.sessionContext.session"
            " && window.jupyterapp.shell.currentWidget.sessionContext.session.kernel"
            " && window.jupyterapp.shell.currentWidget.sessionContext.session.kernel"
            ".connectionStatus === 'connected'"), 120, "the kernel")
        opened = drv.execute_script(PAGE_ERRORS)
        if opened:
            problems.append(f"before running, the page shows: {opened}")
        print(f"live: notebook open, kernel connected after {time.monotonic() - t0:.1f} s")
        t1 = time.monotonic()
        if run_all:
            drv.execute_script("window.jupyterapp.commands.execute('notebook:run-all-cells')")
        else:
            n = drv.execute_script(RUN_CELLS_WITH, "design_widget(")
            if not n:
                raise RuntimeError("no cell of the notebook calls design_widget(")
        found = _wait(lambda: (lambda r: r if r and r[0] is not None and r[1] else None)(
            drv.execute_script(FIND_SLIDER, SLIDER)), 900 if run_all else 300, f"the '{SLIDER}' slider and its figure",
            poll=0.5)
        print(f"live: design explorer drawn {time.monotonic() - t1:.1f} s after "
              + ("Run All" if run_all else "running its cell"))
        handle, img, readout = found
        # the first move is a warm-up (the first redraw after the explorer is drawn fills the
        # figure's caches): it must answer like the others but is not counted in the median
        warm = None
        for i in range(moves + 1):
            handle = drv.execute_script(FIND_SLIDER, SLIDER, True)[0]
            t = time.monotonic()
            handle.send_keys(Keys.ARROW_RIGHT)
            new = _wait(lambda: (lambda r: r if r and r[1] and r[1] != img else None)(
                drv.execute_script(FIND_SLIDER, SLIDER)), 30,
                f"the figure to change after slider move {i + 1}", poll=0.01)
            if i == 0:
                warm = time.monotonic() - t
            else:
                latencies.append(time.monotonic() - t)
            if new[2] == readout:
                problems.append(f"move {i + 1}: the slider readout stayed at {readout}")
            img, readout = new[1], new[2]
        print(f"live: a_o readout now {readout}; warm-up move {warm:.3f} s, then latencies "
              + ", ".join(f"{x:.3f}" for x in latencies) + " s")
        errs = drv.execute_script(PAGE_ERRORS)
        if errs:
            problems.append(f"the page shows errors: {errs}")
        med = statistics.median(latencies)
        # on a machine busier than its cores every process waits its turn: the bound scales
        # with the load average per core (1 on a quiet machine), and the log says so
        load = os.getloadavg()[0] / (os.cpu_count() or 1)
        if load <= 1.0:        # a quiet machine: the target
            bound = quiet_latency
            print(f"live: latency bound {bound:.2f} s (quiet machine, load per core {load:.1f})")
        else:
            bound = max_latency * load
            print(f"live: latency bound {bound:.2f} s (= {max_latency} s under load x load per core {load:.1f})")
        if med > bound:
            problems.append(f"median update latency {med:.3f} s > {bound:.2f} s")
        if (ROOT / "notebooks" / notebook).read_bytes() != before:
            problems.append("the tracked notebook changed during the session")
        problems += _save_and_compare(drv, work / "notebooks", notebook)
        if keep_open:
            input("browser open; press Enter to stop ")
    except Exception as exc:  # report, then clean up
        problems += _failure(exc, drv, work / "live_failure.png", DEBUG)
    finally:
        _shutdown(drv, lab, log)
    if latencies:
        print(f"live: design explorer update latency median {statistics.median(latencies):.3f} s,"
              f" max {max(latencies):.3f} s over {len(latencies)} moves")
    for p in problems:
        print(f"FAIL {p}")
    if problems:
        print(f"live: JupyterLab log kept in {work / 'jupyterlab.log'}")
        return 1
    shutil.rmtree(work, ignore_errors=True)
    print(f"live: ok ({notebook}: figure changed on every a_o move, no widget error)")
    return 0


# ------------------------------------------------------------------ every control of every widget

#: the notebooks with widgets: the call that draws the widget, and the bound of the median update
#: latency on a quiet machine (None: measured and reported, not bounded; the Chapter 6 cycle
#: widget runs a test cycle per setting)
WIDGET_NOTEBOOKS = {"ch4_noise.ipynb": ("noise_widget(", 0.3),
                    "ch5_rounding_explorer.ipynb": ("design_widget(", 0.3),
                    "ch6_2_adaptive_comparison.ipynb": ("cycle_widget(", None)}

CONTROLS = """
// every control of the first interactive widget of the open notebook: [[kind, label, state]..], figure key
const box = window.jupyterapp.shell.currentWidget.node.querySelector('.widget-interact');
if (!box) return null;
const img = box.querySelector('.widget-output img, .jp-OutputArea img');
const key = img ? img.src.length + ':' + img.src.slice(-64) : null;
const out = [];
box.querySelectorAll('.widget-slider, .widget-hslider').forEach(s => {
  const lab = s.querySelector('.widget-label'); const r = s.querySelector('.widget-readout');
  out.push(['slider', lab ? lab.textContent.trim() : '?', r ? r.textContent.trim() : '']); });
box.querySelectorAll('.widget-dropdown').forEach(s => {
  const lab = s.querySelector('.widget-label'); const sel = s.querySelector('select');
  out.push(['dropdown', lab ? lab.textContent.trim() : '?', sel ? String(sel.selectedIndex) : '']); });
box.querySelectorAll('.widget-checkbox').forEach(s => {
  const inp = s.querySelector('input[type=checkbox]');
  const lab = s.querySelector('.widget-label-basic') || s.querySelector('label');
  out.push(['checkbox', lab ? lab.textContent.trim() : '?', inp ? String(inp.checked) : '']); });
box.querySelectorAll('.widget-toggle-buttons').forEach(s => {
  const lab = s.querySelector('.widget-label');
  const act = s.querySelector('button.mod-active');
  out.push(['toggle', lab ? lab.textContent.trim() : '?', act ? act.textContent.trim() : '']); });
const done = box.querySelector('.tuken-updated');
const kernel = done ? [Number(done.dataset.update), Number(done.dataset.seconds)] : null;
return [out, key, document.querySelectorAll('.widget-interact').length, kernel];
"""

CONTROL_ELEMENT = """
// the element to act on for control arguments[0] (kind) labelled arguments[1]
const box = window.jupyterapp.shell.currentWidget.node.querySelector('.widget-interact');
const sel = {slider: '.widget-slider, .widget-hslider', dropdown: '.widget-dropdown',
             checkbox: '.widget-checkbox', toggle: '.widget-toggle-buttons'}[arguments[0]];
for (const s of box.querySelectorAll(sel)) {
  const lab = arguments[0] === 'checkbox' ? (s.querySelector('.widget-label-basic') || s.querySelector('label'))
                                          : s.querySelector('.widget-label');
  if ((lab ? lab.textContent.trim() : '?') !== arguments[1]) continue;
  s.scrollIntoView({block: 'center'});
  if (arguments[0] === 'slider') return s.querySelector('.noUi-handle, input[type=range]');
  if (arguments[0] === 'dropdown') return s.querySelector('select');
  if (arguments[0] === 'checkbox') return s.querySelector('input[type=checkbox]');
  return Array.from(s.querySelectorAll('button')).find(b => !b.classList.contains('mod-active'));
}
return null;
"""


RUN_STATE = """
// the open notebook's Run All state, from its model (cells out of view included): [finished, errors]
const w = window.jupyterapp.shell.currentWidget;
const kernel = w.sessionContext.session && w.sessionContext.session.kernel;
const cells = w.content.model.cells;
const errs = [];
let pending = 0;
for (let i = 0; i < cells.length; i++) {
  const c = cells.get(i);
  if (c.type !== 'code') continue;
  if (c.sharedModel.getSource().trim() && c.executionCount === null) pending += 1;
  c.outputs.toJSON().forEach(o => {
    if (o.output_type === 'error') errs.push('cell ' + i + ': ' + o.ename + ': ' + String(o.evalue).slice(0, 200));
    if (o.output_type === 'stream' && o.name === 'stderr' && /Traceback|Error/.test(String(o.text)))
      errs.push('cell ' + i + ' (stderr): ' + String(o.text).slice(0, 200));
  });
}
const idle = kernel && kernel.status === 'idle';
return [Boolean(idle && (pending === 0 || errs.length)), errs, pending];
"""


def _run_all(drv, notebook: str, timeout: float = 900) -> tuple[float, list[str]]:
    """Run All in the open notebook and wait until the kernel is idle with every cell run (or an
    error stopped it); (seconds, error outputs)."""
    def finished():
        # idle twice, half a second apart: Run All sends the cells one after the other
        if not drv.execute_script(RUN_STATE)[0]:
            return None
        time.sleep(0.5)
        state = drv.execute_script(RUN_STATE)
        return state if state[0] else None

    t0 = time.monotonic()
    drv.execute_script("window.jupyterapp.commands.execute('notebook:run-all-cells')")
    time.sleep(1.0)
    state = _wait(finished, timeout, f"Run All of {notebook} to finish", poll=0.5)
    return time.monotonic() - t0, state[1]


def _open(drv, port: int, token: str, notebook: str) -> None:
    # ?reset: a fresh workspace, so that only this notebook is open
    drv.get(f"http://127.0.0.1:{port}/lab/tree/{notebook}?token={token}&reset")
    _wait(lambda: drv.execute_script(
        "return window.jupyterapp && document.querySelector('.jp-Notebook .jp-Cell')"), 120, "the notebook to open")
    _wait(lambda: drv.execute_script(
        "const w = window.jupyterapp.shell.currentWidget; return w && w.sessionContext"
        " && w.sessionContext.session && w.sessionContext.session.kernel"
        " && w.sessionContext.session.kernel.connectionStatus === 'connected'"), 120, "the kernel")


def _move(drv, kind: str, label: str) -> None:
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import Select
    el = drv.execute_script(CONTROL_ELEMENT, kind, label)
    if el is None:
        raise RuntimeError(f"control {label!r} ({kind}) not found")
    if kind == "slider":
        el.send_keys(Keys.ARROW_RIGHT)
    elif kind == "dropdown":
        sel = Select(el)
        sel.select_by_index((sel.options.index(sel.first_selected_option) + 1) % len(sel.options))
    else:
        el.click()


#: the other pages of Chapters 4, 5, 6.1 and 6.2, which the controls check runs whole (Run All) too
CHAPTER_PAGES = ("ch4_parameter_estimation.ipynb", "ch4_positivity_rule.ipynb", "ch4_throttle_speed_torque.ipynb",
                 "ch5_controller_design.ipynb", "ch5_section_6_1_designs.ipynb", "ch5_1_epa_cycle.ipynb",
                 "ch6_1_self_tuning.ipynb", "ch6_1_campaigns.ipynb", "ch6_2_both_cells.ipynb")


def _kernel_seconds(drv, after: int, timeout: float = 60.0):
    """The kernel-side time of the widget's update number ``after + 1`` or later, from its busy
    line (``tuken.widgets._common.busy_indicator``): (update number, seconds)."""
    return _wait(lambda: (lambda r: r[3] if r and r[3] and r[3][0] > after else None)(
        drv.execute_script(CONTROLS)), timeout, "the widget's kernel-side time of the update", poll=0.01)


def controls_check(notebooks: list[str], max_latency: float, quiet_latency: float,
                   pages: tuple = CHAPTER_PAGES) -> int:
    """Run each widget notebook (Run All) in JupyterLab and move every control of its widget
    once, waiting for the new figure; then run each of ``pages`` (the other pages of Chapters
    4-6.2) whole; save every notebook after its run, in a git copy with the nbstripout filter.
    Fails on an error output, a widget error, a traceback, a control that does not answer (its
    state changes and the figure is redrawn), a Chapter 4 or 5 median update latency over its
    bound, or a save that git sees as a change (or that keeps none of the reader's outputs).

    Two latencies are measured per move: in the kernel, from the new setting to the new figure
    (what the widget's busy line reports: the issue's measure), and in the browser, from the key
    press or click to the new image on the page (the kernel's time plus the messages and the
    page's rendering).  The kernel-side median of a bounded notebook must be at most
    ``quiet_latency`` (0.3 s) on a quiet machine (load average at most one per core), and at most
    ``max_latency`` (1 s) times the load per core on a busier one; the browser-side median at most
    ``max_latency`` times the load per core (at least 1).  Prints the latency table: median and
    maximum per notebook, and every control's two times."""
    work = Path(tempfile.mkdtemp(prefix="tuken-controls-"))
    shutil.copytree(ROOT / "notebooks", work / "notebooks", ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    _git_with_filter(work / "notebooks")
    port, token = _free_port(), secrets.token_hex(16)
    log = open(work / "jupyterlab.log", "w")
    lab = drv = None
    problems: list[str] = []
    table = []
    runs = []
    try:
        lab = start_lab(work / "notebooks", port, token, log)
        drv = browser()
        for nb in list(notebooks) + [p for p in pages if p not in notebooks]:
            _open(drv, port, token, nb)
            took, errors = _run_all(drv, nb)
            runs.append((nb, took))
            print(f"live: {nb}: Run All done in {took:.1f} s" + (f", errors: {errors}" if errors else ", no error"))
            problems += [f"{nb}: {e}" for e in errors]
            if nb in WIDGET_NOTEBOOKS and not errors:
                _controls(drv, nb, max_latency, quiet_latency, problems, table)
            errs = drv.execute_script(PAGE_ERRORS)
            if errs:
                problems.append(f"{nb}: the page shows errors: {errs}")
            # then Save, as a reader does: git sees no change, the reader's outputs stay in the file
            problems += [f"{nb}: {p}" for p in _save_and_compare(drv, work / "notebooks", nb)]
            # stop the kernel, so that the next notebook has the machine to itself
            drv.execute_script("window.jupyterapp.shell.currentWidget.sessionContext.shutdown()")
            time.sleep(1.0)
    except Exception as exc:  # report, then clean up
        problems += _failure(exc, drv, work / "controls_failure.png")
    finally:
        _shutdown(drv, lab, log)
    print("live: latency per control (kernel: new setting -> new figure; browser: control moved -> new image):")
    for nb, label, kind, kernel, browser_s in table:
        print(f"live:   {nb:34s} {label:22s} {kind:9s} kernel {kernel:6.3f} s  browser {browser_s:6.3f} s")
    for p in problems:
        print(f"FAIL {p}")
    if problems:
        print(f"live: JupyterLab log kept in {work / 'jupyterlab.log'}")
        return 1
    shutil.rmtree(work, ignore_errors=True)
    print(f"live: controls ok ({len(runs)} notebooks run whole and saved, no error, git status clean; every "
          f"control of the {len(notebooks)} widgets moved once, each redrew its figure)")
    return 0


def _controls(drv, nb: str, max_latency: float, quiet_latency: float, problems: list, table: list) -> None:
    """Move every control of the widget of the open notebook once (see :func:`controls_check`)."""
    _, bound_quiet = WIDGET_NOTEBOOKS[nb]
    found = _wait(lambda: (lambda r: r if r and r[0] and r[1] else None)(drv.execute_script(CONTROLS)),
                  120, f"the widget of {nb} and its figure", poll=0.5)
    print(f"live: {nb}: widget controls: " + ", ".join(f"{k} {lab!r}" for k, lab, _ in found[0]))
    kernel_s, browser_s = [], []
    for kind, label, state in found[0]:
        now = drv.execute_script(CONTROLS)
        key, seen = now[1], (now[3] or (0, 0.0))[0]
        t = time.monotonic()
        _move(drv, kind, label)
        try:
            new = _wait(lambda: (lambda r: r if r and r[1] and r[1] != key else None)(
                drv.execute_script(CONTROLS)), 180, f"the figure to change after moving {label!r}", poll=0.01)
            dt = time.monotonic() - t
            _, kt = _kernel_seconds(drv, seen)
        except TimeoutError as exc:
            problems.append(f"{nb}: {exc}")
            continue
        kernel_s.append(kt)
        browser_s.append(dt)
        after = {lab_: st for _, lab_, st in new[0]}
        if after.get(label) == state:
            problems.append(f"{nb}: moving {label!r} left its state at {state!r}")
        table.append((nb, label, kind, kt, dt))
    if not kernel_s:
        return
    kmed, bmed = statistics.median(kernel_s), statistics.median(browser_s)
    load = os.getloadavg()[0] / (os.cpu_count() or 1)
    line = (f"live: {nb}: {len(kernel_s)} controls, median / max update latency: kernel {kmed:.3f} / "
            f"{max(kernel_s):.3f} s, browser {bmed:.3f} / {max(browser_s):.3f} s; ")
    if bound_quiet is None:
        print(line + "reported (no bound)")
        return
    kbound = quiet_latency if load <= 1.0 else max_latency * load
    bbound = max_latency * max(load, 1.0)
    print(line + f"bounds: kernel {kbound:.2f} s ({'quiet machine' if load <= 1.0 else 'busy machine'}, "
          f"load per core {load:.1f}), browser {bbound:.2f} s")
    if kmed > kbound:
        problems.append(f"{nb}: median kernel-side update latency {kmed:.3f} s > {kbound:.2f} s")
    if bmed > bbound:
        problems.append(f"{nb}: median browser-side update latency {bmed:.3f} s > {bbound:.2f} s")


# ------------------------------------------------------------------ the reading check (MyST)

#: raw MyST that must not show in a rendered markdown cell
RAW_MYST = ("{glue", "{eval}", ":class:", "```{", ":::{", "{dropdown}", "{admonition}", "{index}")

READ_PAGE = """
const nb = window.jupyterapp.shell.currentWidget.content;
const out = {raw: [], visibleHelpers: [], text: '', rendered: 0, markdown: 0, cells: nb.widgets.length, errors: []};
nb.widgets.forEach((c, i) => {
  const m = c.model;
  if (m.type === 'markdown') out.markdown += 1;
  const tags = (m.getMetadata && m.getMetadata('tags')) || [];
  const hidden = tags.includes('remove-cell') || tags.includes('remove-input') || tags.includes('hide-input');
  if (m.type === 'markdown') {
    const r = c.node.querySelector('.jp-RenderedMarkdown, .jp-MarkdownOutput, .myst');
    if (r && c.rendered !== false) { out.rendered += 1; out.text += '\\n' + r.innerText; }
    r && r.querySelectorAll('.admonition-error, .myst-error, [class*="error"]').forEach(e =>
      out.errors.push(i + ': ' + e.innerText.slice(0, 160)));
  } else if (m.type === 'code' && hidden) {
    const ed = c.node.querySelector('.jp-InputArea-editor');
    if (ed && ed.offsetParent !== null && ed.getBoundingClientRect().height > 0) out.visibleHelpers.push(i);
  }
});
return out;
"""


def _executed_copy(path: Path):
    """The notebook at *path* with the outputs and evaluated inline expressions of its current
    execution (``tests/nbcache.py``: from the cache, or run now), as a reader's Run All leaves it."""
    sys.path.insert(0, str(ROOT / "tests"))
    import nbcache
    import nbformat

    ex = nbcache.execute(path)
    if ex.error:
        raise RuntimeError(f"{path.name} did not execute:\n{ex.error}")
    stored = nbformat.read(path, as_version=4)
    run = [c for c in ex.notebook.cells if c.cell_type == "code"]
    exprs = {}
    for cell in ex.notebook.cells:
        for item in cell.get("metadata", {}).get("user_expressions", []):
            exprs[item["expression"]] = item["result"]
    code = iter(run)
    for cell in stored.cells:
        if cell.cell_type == "code":
            done = next(code)
            cell.outputs, cell.execution_count = done.outputs, done.get("execution_count")
        elif cell.cell_type == "markdown":
            found = nbcache.inline_expressions(cell.source)
            if found:
                cell.metadata["user_expressions"] = [{"expression": e, "result": exprs[e]} for e in found]
    return stored, exprs


def reading_check(notebooks: list[str]) -> int:
    """Open each notebook (an executed copy, as Run All leaves it) in JupyterLab with jupyterlab-myst
    and fail on raw MyST, a MyST error, a visible helper cell, or an inline number that does not
    render the value the built book shows (the same stored result)."""
    import nbformat

    work = Path(tempfile.mkdtemp(prefix="tuken-read-"))
    (work / "notebooks").mkdir()
    expected = {}
    for name in notebooks:
        nb, exprs = _executed_copy(ROOT / "notebooks" / name)
        nbformat.write(nb, work / "notebooks" / name)
        expected[name] = {e: r["data"]["text/plain"].strip("'\"") for e, r in exprs.items()}
    port, token = _free_port(), secrets.token_hex(16)
    log = open(work / "jupyterlab.log", "w")
    lab = drv = None
    problems = []
    try:
        lab = start_lab(work / "notebooks", port, token, log)
        drv = browser()
        for name in notebooks:
            drv.get(f"http://127.0.0.1:{port}/lab/tree/{name}?token={token}")
            _wait(lambda: drv.execute_script(
                "return window.jupyterapp && window.jupyterapp.shell.currentWidget"
                " && window.jupyterapp.shell.currentWidget.content"
                " && document.querySelector('.jp-Notebook .jp-Cell')"), 120, f"{name} to open")
            # render every markdown cell: scroll through the notebook (cells render when shown)
            drv.execute_script("""
                const nb = window.jupyterapp.shell.currentWidget.content;
                nb.widgets.forEach(c => { if (c.model.type === 'markdown') c.rendered = true; });""")
            time.sleep(1.0)
            # a cell renders when it is scrolled into view: scroll through until every markdown cell
            # has rendered (more slowly on each pass, for a busy machine), at most four passes
            for attempt in range(4):
                for frac in range(0, 101, 5):
                    drv.execute_script("const n = document.querySelector('.jp-WindowedPanel-outer,"
                                       " .jp-Notebook'); n.scrollTop = n.scrollHeight * arguments[0] / 100;", frac)
                    time.sleep(0.15 * (attempt + 1))
                page = drv.execute_script(READ_PAGE)
                if page and page["rendered"] >= page["markdown"]:
                    break
            page = _wait(lambda: (lambda r: r if r and r["rendered"] else None)(
                drv.execute_script(READ_PAGE)), 60, f"{name}'s markdown to render")
            text = page["text"]
            raw = [r for r in RAW_MYST if r in text]
            if raw:
                i = text.index(raw[0])
                problems.append(f"{name}: raw MyST {raw} shows: ...{text[max(0, i - 60):i + 60]!r}...")
            if page["errors"]:
                problems.append(f"{name}: MyST errors: {page['errors'][:3]}")
            if page["visibleHelpers"]:
                problems.append(f"{name}: helper cells visible: {page['visibleHelpers'][:10]}")
            missing = [f"{e} = {v}" for e, v in expected[name].items() if v not in text]
            if missing:
                shown = [e.split(" = ")[0] for e in missing if e.split(" = ")[0] in text]
                problems.append(f"{name}: inline numbers not rendered as in the book: {missing[:6]}"
                                + (f" (shown as the expression: {shown[:6]})" if shown else ""))
            print(f"live: {name}: {page['rendered']} markdown cells rendered, "
                  f"{len(expected[name])} inline numbers, raw MyST {len(raw)}, "
                  f"visible helper cells {len(page['visibleHelpers'])}")
    except Exception as exc:  # report, then clean up
        problems += _failure(exc, drv, work / "read_failure.png")
    finally:
        _shutdown(drv, lab, log)
    for p in problems:
        print(f"FAIL {p}")
    if problems:
        print(f"live: reading check files kept in {work}")
        return 1
    shutil.rmtree(work, ignore_errors=True)
    print(f"live: reading ok ({len(notebooks)} notebooks: no raw MyST, no visible helper cell, "
          "inline numbers as in the book)")
    return 0


def myst_notebooks() -> list[str]:
    """The notebooks whose markdown uses inline expressions or directives."""
    import json
    import re

    out = []
    for p in sorted((ROOT / "notebooks").glob("*.ipynb")):
        md = "".join("".join(c["source"]) for c in json.loads(p.read_text(encoding="utf-8"))["cells"]
                     if c["cell_type"] == "markdown")
        if re.search(r"\{(eval|glue)|^(```|:::)\{", md, re.M):
            out.append(p.name)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--notebook", default="ch5_rounding_explorer.ipynb")
    ap.add_argument("--moves", type=int, default=7, help="slider moves counted (after one warm-up move)")
    ap.add_argument("--max-latency", type=float, default=1.0,
                    help="bound of the median latency under load, per unit of load per core (s)")
    ap.add_argument("--quiet-latency", type=float, default=0.3,
                    help="bound of the median latency on a quiet machine (load per core <= 1) (s)")
    ap.add_argument("--keep-open", action="store_true")
    ap.add_argument("--run-all", action="store_true",
                    help="run every cell (Run All) instead of the widget's own cell")
    ap.add_argument("--reading", nargs="*", metavar="NOTEBOOK",
                    help="the reading check instead: open these notebooks (default: every notebook "
                         "with inline expressions or directives) as executed copies and check the "
                         "rendered MyST")
    ap.add_argument("--controls", nargs="*", metavar="NOTEBOOK",
                    help="the controls check instead: Run All of these widget notebooks (default: all "
                         f"three, {', '.join(WIDGET_NOTEBOOKS)}) and every control moved once")
    a = ap.parse_args(argv)
    if a.controls is not None:
        return controls_check(a.controls or list(WIDGET_NOTEBOOKS), a.max_latency, a.quiet_latency)
    if a.reading is not None:
        return reading_check(a.reading or myst_notebooks())
    return check(a.notebook, a.moves, a.max_latency, a.keep_open, a.run_all, a.quiet_latency)


if __name__ == "__main__":
    sys.stdout.reconfigure(line_buffering=True)
    sys.exit(main())
