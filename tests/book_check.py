"""Headless-browser check of the built book (run by .ci/run after `jupyter-book build`).

For the index and every page in ``_toc.yml`` it loads the built HTML in Debian's Chromium
(headless, offline flags), lets MathJax finish, and fails when a page

* is blank (its rendered text is almost empty, or its screenshot is one flat colour),
* shows unrendered TeX (``\\(``, ``\\[``, ``$$`` or ``\\frac`` left in the visible text),
* has a broken image (an ``<img>`` whose file does not exist or that the browser could not decode),
* has content wider than the text column (an element that sticks out of ``article`` and is not
  inside a container that scrolls sideways), at the desktop width (1280 px) or on a phone (420 px),
* shows internal notes in its visible text: a finding id (``S18``, ``C10``, ``F2``: allowed on
  the errata page only) or an erratum id (``E6.4``, ``EC.8``: allowed on the errata page, where
  they name its entries, and on the Appendix C map, which points each listing slip to one), a
  transcription line number (``lines 97-124``, ``text line 1302``, ``(l. 1789)``), a path into
  ``book/findings/``, or an ``NBVAL`` test tag (also in visible code),
* has a figure without a numbered caption: every image a code cell draws must be followed,
  before the next drawing cell, by a paragraph that starts ``Figure N``/``Fig N`` or
  ``Static stand-in N`` (images inside collapsed solutions are exempt).

It prints, per page, the page height in px at both widths and the number of elements wider than
the column (``--measure-only`` reports without failing).

Screenshots are written to ``_build/screenshots/``.  Usage: ``python tests/book_check.py [_build/html]``.
"""
from __future__ import annotations

import html.parser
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
    // closed dropdowns (solutions, Provenance) are not visible text
    clone.querySelectorAll('details:not([open])').forEach(function (d) {
      Array.from(d.childNodes).forEach(function (ch) { if (ch.nodeName !== 'SUMMARY') ch.remove(); });
    });
    clone.querySelectorAll('script, style, mjx-assistive-mml, .MathJax_Preview, pre, code, .highlight').forEach(function (e) { e.remove(); });
    var art = document.querySelector('article.bd-article') || main;
    var colRight = art.getBoundingClientRect().right + 1;
    var wide = [];
    art.querySelectorAll('*').forEach(function (e) {
      var r = e.getBoundingClientRect();
      if (r.width === 0 || r.right <= colRight) return;
      for (var p = e.parentElement; p && p !== art; p = p.parentElement) {
        var ox = getComputedStyle(p).overflowX;
        if ((ox === 'auto' || ox === 'scroll' || ox === 'hidden') && p.getBoundingClientRect().right <= colRight) return;
      }
      if (wide.length < 200) wide.push(e.tagName.toLowerCase() + '.' + (e.className || '').toString().split(' ')[0] + ' +' + Math.round(r.right - colRight) + 'px');
    });
    var nocap = [];
    art.querySelectorAll('.cell_output img').forEach(function (im) {
      if (im.closest('details') || im.closest('.dropdown')) return;
      var cell = im.closest('div.cell');
      if (!cell) return;
      var ok = false, n = cell.nextElementSibling;
      for (var k = 0; n && k < 6 && !ok; k++, n = n.nextElementSibling) {
        if (n.matches('div.cell') && n.querySelector('.cell_output img')) break;
        if (/^\s*(Figure|Fig\.?|Static stand-in)\s+[A-Z]?\\.?\d/.test(n.innerText || '')) ok = true;
        if (/^H[1-6]$/.test(n.tagName) || n.matches('section')) break;
      }
      if (!ok) nocap.push((im.getAttribute('src') || '').split('/').pop());
    });
    var full = art.cloneNode(true);
    full.querySelectorAll('script, style, mjx-assistive-mml').forEach(function (e) { e.remove(); });
    var out = document.createElement('pre');
    out.id = 'tuken-probe';
    out.textContent = JSON.stringify({broken: bad, text: clone.innerText || clone.textContent,
      full: full.innerText || full.textContent, wide: wide, nocap: nocap,
      height: document.documentElement.scrollHeight,
      pagewide: document.documentElement.scrollWidth > window.innerWidth + 1});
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


# internal notes that must not reach the reader (see the module docstring)
NOTE_PATTERNS = {
    "finding id": r"\b(?:findings?\s+)?[SCF]\d{1,2}\b(?![.,]\d)",
    "erratum id": r"\b(?:EC|EA|E\d)\.\d+\b",
    "transcription line number": r"\b(?:text |transcription )?lines? \d+(?:\s*[-–]\s*\d+)?\b|\(l\. ?\d+",
    "path of an engineering note": r"book/findings/|findings_[a-z0-9]+\.md",
}
# Errata ids name the entries of the errata page; they may appear there and on the Appendix C map,
# which cross-references each listing slip to its erratum.  Finding ids (engineering notes)
# belong in closed Provenance dropdowns everywhere else.
ALLOWED = {"finding id": ("notebooks/errata",),
           "erratum id": ("notebooks/errata", "book/appendix_c_fortran_map")}


def internal_notes(visible: str, full: str, page_name: str) -> list[str]:
    """Internal engineering notes found in a page's visible text (``full`` includes code)."""
    out = []
    for what, pattern in NOTE_PATTERNS.items():
        if page_name in ALLOWED.get(what, ()):
            continue
        hit = re.search(pattern, visible)
        if hit:
            ctx = visible[max(0, hit.start() - 40): hit.end() + 40].replace("\n", " ")
            out.append(f"{what} in the text: ...{ctx}...")
    if "NBVAL" in full:
        out.append("an NBVAL test tag is visible")
    return out


def probe(browser: str, probe_page: Path, width: int) -> dict | None:
    import html as _html
    import json
    with tempfile.TemporaryDirectory() as ud:
        dom = subprocess.run([browser, *FLAGS, f"--user-data-dir={ud}", f"--window-size={width},1600",
                              "--dump-dom", probe_page.as_uri()],
                             capture_output=True, text=True, timeout=180).stdout
    m = re.search(r'<pre id="tuken-probe">(.*?)</pre>', dom, re.S)
    return json.loads(_html.unescape(m.group(1))) if m else None


MEASURES: dict = {}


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
        data = probe(browser, probe_page, 1280)
        phone = probe(browser, probe_page, 420)
        with tempfile.TemporaryDirectory() as ud:
            shot = shots / (page.relative_to(html_dir).with_suffix("").as_posix().replace("/", "__") + ".png")
            subprocess.run([browser, *FLAGS, f"--user-data-dir={ud}", f"--screenshot={shot}",
                            "--window-size=1280,1600", page.as_uri()], capture_output=True, timeout=120)
    finally:
        probe_page.unlink(missing_ok=True)
    if not data or not phone:
        problems.append("the page did not finish loading (probe missing)")
        return problems
    name = page.relative_to(html_dir).with_suffix("").as_posix()
    MEASURES[name] = (data["height"], len(data["wide"]), phone["height"], len(phone["wide"]))
    visible = data["text"]
    for label, d in (("1280 px", data), ("420 px", phone)):
        if d["wide"]:
            problems.append(f"{len(d['wide'])} elements wider than the column at {label}: "
                            + ", ".join(d["wide"][:5]))
        elif d["pagewide"]:
            problems.append(f"the page scrolls sideways at {label}")
    problems += internal_notes(visible, data["full"], name)
    for src in data["nocap"]:
        problems.append(f"figure without a numbered caption: {src}")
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
    measure_only = "--measure-only" in argv
    argv = [a for a in argv if a != "--measure-only"]
    html_dir = (Path(argv[0]) if argv else ROOT / "_build" / "html").resolve()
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
    print("page height [px] and elements wider than the column, at 1280 px | 420 px:")
    for name, (h, w, hp, wp) in MEASURES.items():
        print(f"  {name:45s} {h:8d} {w:4d} | {hp:8d} {wp:4d}")
    print(f"book_check: {len(pages) - failed} pages ok, {failed} with problems; screenshots in {shots}")
    return 0 if measure_only else (1 if failed else 0)


if __name__ == "__main__":
    sys.exit(main())
