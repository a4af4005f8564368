"""Headless-browser check of the built book (run by .ci/run after `jupyter-book build`).

For the index and every page in ``_toc.yml`` it loads the built HTML in one headless session of
Debian's Chromium (Selenium with ``chromium-driver``, offline flags), waits until the images have
loaded and MathJax has typeset the page, and fails when a page

* is blank (its rendered text is almost empty, or its screenshot is one flat colour),
* shows unrendered TeX (``\\(``, ``\\[``, ``$$`` or ``\\frac`` left in the visible text),
* has a broken image (an ``<img>`` whose file does not exist or that the browser could not decode),
* has content wider than the text column (an element that sticks out of ``article`` and is not
  inside a container that scrolls sideways), at the desktop width (1280 px) or on a phone (420 px),
* shows maintainers' notes to the reader, in its text, in its shown code (comments included) or
  inside a dropdown, open or closed: a finding id (``S18``, ``C10``, ``F2``, ``finding 10``) or a
  reference to the unpublished engineering notes (``Engineering notes behind this paragraph``,
  ``(the engineering notes)``), an erratum id (``E6.4``, ``EC.8``: allowed on the errata page,
  where they name its entries, and on the Appendix C map, which points each listing slip to one),
  a transcription line number (``lines 97-124``, ``text line 1302``, ``(l. 1789)``), a path into
  ``book/findings/``, project history (``the configuration this book used before it followed the
  listing``), or an ``NBVAL`` test tag,
* is longer than :data:`MAX_HEIGHT_PX` (15,000 px) at 1280 px: a page should hold one idea,
* has a figure without a numbered caption: every image a code cell draws must be followed,
  before the next drawing cell, by a paragraph that starts ``Figure N``/``Fig N`` or
  ``Static stand-in N`` (images inside collapsed solutions are exempt).

* shows its first result more than :data:`MAX_FIRST_RESULT_PX` (1,200 px) from the top at 1280 px:
  a reader meets a figure, a table or a cell's output (printed text, a computed list, a result
  table folded under its summary line; not one inside a closed dropdown) within the first screen
  and a half.  Prose pages, with no result at all, are exempt.

It prints, per page, the page height in px at both widths, the number of elements wider than
the column, and how far down (px at 1280 px) the first result is ("-" for prose pages);
``--measure-only`` reports everything without failing.

Screenshots are written to ``_build/screenshots/``.  Usage: ``python tests/book_check.py [_build/html]``.
"""
from __future__ import annotations

import html.parser
import re
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FLAGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars"]

# run in the loaded page (after MathJax has typeset it); returns what the checks need
PROBE = r"""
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
    if (/^\s*(Figure|Fig\.?|Static stand-in)\s+[A-Z]?\.?\d/.test(n.innerText || '')) ok = true;
    if (/^H[1-6]$/.test(n.tagName) || n.matches('section')) break;
  }
  if (!ok) nocap.push((im.getAttribute('src') || '').split('/').pop());
});
var full = art.cloneNode(true);
full.querySelectorAll('script, style, mjx-assistive-mml').forEach(function (e) { e.remove(); });
// everything a reader can open: closed dropdowns and collapsed inputs included (textContent)
var notes = full.cloneNode(true);
notes.querySelectorAll('mjx-container, .MathJax').forEach(function (e) { e.remove(); });
// the first result a reader meets: a figure, a table or a cell's output (printed text, a computed
// list or sentence, a result table folded under its summary line), from the top; not one inside a
// closed dropdown
var first = null;
art.querySelectorAll('.cell_output, table, figure img').forEach(function (e) {
  if (first !== null || e.closest('details') || e.getBoundingClientRect().height === 0) return;
  first = Math.round(e.getBoundingClientRect().top + window.scrollY);
});
return {broken: bad, text: clone.innerText || clone.textContent, first: first,
  full: full.innerText || full.textContent, notes: notes.textContent, wide: wide, nocap: nocap,
  height: document.documentElement.scrollHeight,
  pagewide: document.documentElement.scrollWidth > window.innerWidth + 1};
"""

# resolves when MathJax (if the page loads it) has finished typesetting, and the images have loaded
READY = r"""
var done = arguments[arguments.length - 1];
function imgs() { return Array.from(document.images).every(function (im) { return im.complete; }); }
function wait() { if (document.readyState === "complete" && imgs()) { finish(); } else { setTimeout(wait, 50); } }
function finish() {
  var mj = window.MathJax;
  if (mj && mj.startup && mj.startup.promise) { mj.startup.promise.then(function () { done(true); }, function () { done(false); }); }
  else { done(true); }
}
wait();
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
    "finding id": r"\b(?:findings?\s+)?[SCF]\d{1,2}\b(?![.,]\d)|\bfindings? \d+\b",
    "reference to the engineering notes": r"[Ee]ngineering notes|\bthe project's findings\b|\bprovenance file\b",
    "erratum id": r"\b(?:EC|EA|E\d)\.\d+\b",
    "transcription line number": r"\b(?:text |transcription )?lines? \d+(?:\s*[-–]\s*\d+)?\b|\(l\. ?\d+",
    "path of an engineering note": r"book/findings/|findings_[a-z0-9]+\.md",
    "project history": (r"\b(?:this|the) (?:book|project|page) (?:used|had|did|showed) before\b"
                        r"|\bbefore (?:it|the book|this book) followed\b|\bin an earlier version of (?:this|the) book\b"),
}
# Errata ids name the entries of the errata page; they may appear there and on the Appendix C map,
# which cross-references each listing slip to its erratum.  Nothing else is allowed anywhere.
ALLOWED = {"erratum id": ("notebooks/errata", "book/appendix_c_fortran_map")}
#: the longest page, at 1280 px (issue: pages of one idea)
MAX_HEIGHT_PX = 15000
#: the first result (figure, table or cell output) of a page must start within this many px of the top
MAX_FIRST_RESULT_PX = 1200


def internal_notes(visible: str, full: str, page_name: str) -> list[str]:
    """Maintainers' notes found in what a reader of the page can see or open: ``full`` is the
    page's text with its shown code and the content of its dropdowns, open or closed."""
    out = []
    text = visible + "\n" + full
    for what, pattern in NOTE_PATTERNS.items():
        if any(page_name == a or page_name.startswith(a + "_") for a in ALLOWED.get(what, ())):
            continue                        # the errata page and its sections (errata_ch3, ...)
        hit = re.search(pattern, text)
        if hit:
            ctx = text[max(0, hit.start() - 40): hit.end() + 40].replace("\n", " ")
            out.append(f"{what}: ...{ctx}...")
    if "NBVAL" in text:
        out.append("an NBVAL test tag is visible")
    return out


def open_browser():
    """One headless Chromium session (Selenium with Debian's chromium-driver) for every page."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium()
    for flag in FLAGS:
        opts.add_argument(flag)
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver") or "/usr/bin/chromedriver"),
                              options=opts)
    driver.set_script_timeout(120)
    driver.set_page_load_timeout(180)
    return driver


def probe(driver, width: int) -> dict | None:
    """Lay the loaded page out at ``width`` px and run :data:`PROBE` in it."""
    driver.set_window_size(width, 1600)
    driver.execute_async_script("var done = arguments[0]; requestAnimationFrame(function () {"
                                " requestAnimationFrame(function () { done(true); }); });")
    return driver.execute_script(PROBE)


MEASURES: dict = {}


def check_page(driver, page: Path, shots: Path, html_dir: Path) -> list[str]:
    problems = []
    text = page.read_text(encoding="utf-8")
    parser = _Imgs()
    parser.feed(text)
    for src in parser.srcs:
        if src.startswith(("http:", "https:", "//")):
            problems.append(f"remote image {src}")
        elif not src.startswith("data:") and not (page.parent / src.split("#")[0].split("?")[0]).exists():
            problems.append(f"missing image file {src}")
    shot = shots / (page.relative_to(html_dir).with_suffix("").as_posix().replace("/", "__") + ".png")
    driver.set_window_size(1280, 1600)
    driver.get(page.as_uri())
    ready = driver.execute_async_script(READY)
    if not ready:
        problems.append("MathJax failed to typeset the page")
    data = probe(driver, 1280)
    driver.save_screenshot(str(shot))
    phone = probe(driver, 420)
    if not data or not phone:
        problems.append("the page did not finish loading (probe missing)")
        return problems
    name = page.relative_to(html_dir).with_suffix("").as_posix()
    MEASURES[name] = (data["height"], len(data["wide"]), phone["height"], len(phone["wide"]), data.get("first"))
    visible = data["text"]
    for label, d in (("1280 px", data), ("420 px", phone)):
        if d["wide"]:
            problems.append(f"{len(d['wide'])} elements wider than the column at {label}: "
                            + ", ".join(d["wide"][:5]))
        elif d["pagewide"]:
            problems.append(f"the page scrolls sideways at {label}")
    problems += internal_notes(visible, data.get("notes") or data["full"], name)
    first = data.get("first")
    if first is not None and first > MAX_FIRST_RESULT_PX:
        problems.append(f"the first result is {first} px from the top at 1280 px (more than "
                        f"{MAX_FIRST_RESULT_PX}): bring a figure, a table or a result forward")
    if data["height"] > MAX_HEIGHT_PX:
        problems.append(f"page is {data['height']} px high at 1280 px (more than {MAX_HEIGHT_PX}): "
                        "split it into pages of one idea")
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
    measure_only = "--measure-only" in argv
    argv = [a for a in argv if a != "--measure-only"]
    html_dir = (Path(argv[0]) if argv else ROOT / "_build" / "html").resolve()
    if not (html_dir / "index.html").exists():
        print(f"book_check: {html_dir}/index.html not found; build the book first")
        return 1
    driver = open_browser()
    shots = html_dir.parent / "screenshots"
    shots.mkdir(exist_ok=True)
    pages = [html_dir / f"{name}.html" for name in toc_pages()]
    failed = 0
    try:
        for page in pages:
            if not page.exists():
                print(f"FAIL {page}: page missing from the build")
                failed += 1
                continue
            problems = check_page(driver, page, shots, html_dir)
            print(f"{'ok  ' if not problems else 'FAIL'} {page.relative_to(html_dir)}", flush=True)
            for p in problems:
                print(f"       {p}")
            failed += bool(problems)
    finally:
        driver.quit()
    print("page height [px] and elements wider than the column, at 1280 px | 420 px; top of the first result at 1280 px:")
    for name, (h, w, hp, wp, first) in MEASURES.items():
        print(f"  {name:45s} {h:8d} {w:4d} | {hp:8d} {wp:4d} | {'-' if first is None else first:>6}")
    print(f"book_check: {len(pages) - failed} pages ok, {failed} with problems; screenshots in {shots}")
    return 0 if measure_only else (1 if failed else 0)


if __name__ == "__main__":
    sys.exit(main())
