"""Headless-browser check of the built book (run by .ci/run after `jupyter-book build`).

For the index and every page in ``_toc.yml`` it loads the built HTML in Debian's Chromium
(headless, offline flags), lets MathJax finish, and fails when a page

* is blank (its rendered text is almost empty, or its screenshot is one flat colour),
* shows unrendered TeX (``\\(``, ``\\[``, ``$$`` or ``\\frac`` left in the visible text),
* has a broken image (an ``<img>`` whose file does not exist or that the browser could not decode).

Screenshots are written to ``_build/screenshots/``.  Usage: ``python tests/book_check.py [_build/html]``.
"""
from __future__ import annotations

import html.parser
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--virtual-time-budget=15000"]

# a script that runs in the page after load and writes its findings into the DOM
PROBE = """
<script>
window.addEventListener('load', function () {
  setTimeout(function () {
    var bad = [];
    document.querySelectorAll('img').forEach(function (im) {
      if (!im.complete || im.naturalWidth === 0) bad.push(im.getAttribute('src'));
    });
    var main = document.querySelector('main') || document.body;
    var clone = main.cloneNode(true);
    clone.querySelectorAll('script, style, mjx-assistive-mml, .MathJax_Preview, pre, code, .highlight').forEach(function (e) { e.remove(); });
    var out = document.createElement('pre');
    out.id = 'tuken-probe';
    out.textContent = JSON.stringify({broken: bad, text: clone.innerText || clone.textContent});
    document.body.appendChild(out);
  }, 8000);
});
</script>
"""


def toc_pages() -> list[str]:
    """Document names listed in _toc.yml (root and every `file:` entry)."""
    names = []
    for line in (ROOT / "_toc.yml").read_text().splitlines():
        m = re.match(r"\s*(?:-\s*)?(root|file):\s*(\S+)", line)
        if m:
            names.append(m.group(2))
    return names


def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    raise SystemExit("book_check: no chromium on PATH (apt-get install chromium)")


class _Imgs(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.srcs = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.srcs.append(dict(attrs).get("src", ""))


def check_page(browser: str, page: Path, shots: Path, html_dir: Path) -> list[str]:
    problems = []
    text = page.read_text(encoding="utf-8")
    parser = _Imgs()
    parser.feed(text)
    for src in parser.srcs:
        if src.startswith(("http:", "https:", "//")):
            problems.append(f"remote image {src}")
        elif not src.startswith("data:") and not (page.parent / src.split("#")[0].split("?")[0]).exists():
            problems.append(f"missing image file {src}")
    probe_page = page.with_name(page.stem + ".__probe__.html")
    probe_page.write_text(text.replace("</body>", PROBE + "</body>"), encoding="utf-8")
    try:
        with tempfile.TemporaryDirectory() as ud:
            dom = subprocess.run([browser, *FLAGS, f"--user-data-dir={ud}", "--dump-dom", probe_page.as_uri()],
                                 capture_output=True, text=True, timeout=120).stdout
        with tempfile.TemporaryDirectory() as ud:
            shot = shots / (page.relative_to(html_dir).with_suffix("").as_posix().replace("/", "__") + ".png")
            subprocess.run([browser, *FLAGS, f"--user-data-dir={ud}", f"--screenshot={shot}",
                            "--window-size=1280,1600", page.as_uri()], capture_output=True, timeout=120)
    finally:
        probe_page.unlink(missing_ok=True)
    m = re.search(r'<pre id="tuken-probe">(.*?)</pre>', dom, re.S)
    if not m:
        problems.append("the page did not finish loading (probe missing)")
        return problems
    import html as _html
    import json
    data = json.loads(_html.unescape(m.group(1)))
    visible = data["text"]
    if len(visible.strip()) < 200:
        problems.append(f"page is nearly blank ({len(visible.strip())} characters of text)")
    for pattern in (r"\\\(", r"\\\[", r"\$\$", r"\\frac", r"\\begin\{", r"\$[^$\n]{0,80}\\[a-zA-Z]+"):
        hit = re.search(pattern, visible)
        if hit:
            ctx = visible[max(0, hit.start() - 40): hit.end() + 40].replace("\n", " ")
            problems.append(f"unrendered TeX: ...{ctx}...")
            break
    for src in data["broken"]:
        problems.append(f"broken image {src}")
    if shot.exists():
        import matplotlib.image as mpimg
        img = mpimg.imread(shot)
        if img.std() < 1e-3:
            problems.append("screenshot is one flat colour")
    else:
        problems.append("no screenshot was written")
    return problems


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    html_dir = (Path(argv[0]) if argv else ROOT / "_build" / "html").resolve()
    if not (html_dir / "index.html").exists():
        print(f"book_check: {html_dir}/index.html not found; build the book first")
        return 1
    browser = chromium()
    shots = html_dir.parent / "screenshots"
    shots.mkdir(exist_ok=True)
    pages = [html_dir / f"{name}.html" for name in toc_pages()]
    failed = 0
    for page in pages:
        if not page.exists():
            print(f"FAIL {page}: page missing from the build")
            failed += 1
            continue
        problems = check_page(browser, page, shots, html_dir)
        status = "ok  " if not problems else "FAIL"
        print(f"{status} {page.relative_to(html_dir)}")
        for p in problems:
            print(f"       {p}")
        failed += bool(problems)
    print(f"book_check: {len(pages) - failed} pages ok, {failed} with problems; screenshots in {shots}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
