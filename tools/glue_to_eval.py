"""Turn a notebook's myst-nb ``{glue:text}`` numbers into MyST ``{eval}`` inline expressions.

Why: JupyterLab (with jupyterlab-myst) renders ``{eval}`expr``` from the running kernel, and the book
build renders the same expressions from the executed copy (``tests/nbcache.py`` evaluates them where
the markdown cell stands and ``tools/myst_eval_cache.py`` reads them back), so a number reads the
same live and built.  ``{glue:text}`` renders only in the built book.

What it does, per notebook:

* every ``glue("key", expr, display=False)`` call becomes ``key = format(expr, "<spec>")`` (the
  format spec of the markdown's ``{glue:text}`key:<spec>```; ``str(expr)`` when there is none; a key
  shown with two specs gets one variable per spec, ``key__<n>``), and ``from myst_nb import glue``
  goes;
* every ``{glue:text}`key:spec``` / ``{glue}`key``` becomes ``{eval}`variable```;
* an inline expression is evaluated when its markdown cell is reached (Run All, or the executor), so
  a glue cell *after* its markdown cell moves before it: the whole cell when only markdown and
  hidden cells stand between them (nothing executes in between, so nothing changes), except its
  ``assert`` statements and ``reference.quoted(...)`` calls, which stay after the text they back
  (``tests/prose_numbers.py``).  A glue call behind a visible code cell is moved only if that cell
  neither binds a name the moved cell reads nor reads a name it binds; otherwise the tool stops and
  names the key (move it by hand).

Usage: ``python tools/glue_to_eval.py [--check] notebooks/x.ipynb ...``.  Re-runnable: a notebook
without glue is left as it is.  ``--check`` exits 1 if a notebook still uses glue.
"""
from __future__ import annotations

import ast
import json
import re
import sys
from pathlib import Path

GLUE_ROLE = re.compile(r"\{glue(?::text)?\}`([A-Za-z_]\w*)(?::([^`]*))?`")
IMPORT = re.compile(r"^from myst_nb import glue\s*\n?", re.M)


def _src(cell) -> str:
    s = cell.get("source", "")
    return "".join(s) if isinstance(s, list) else s


def _set_src(cell, text: str) -> None:
    lines = text.splitlines(keepends=True)
    cell["source"] = lines


def _hidden(cell) -> bool:
    return "remove-cell" in cell.get("metadata", {}).get("tags", [])


def _names(tree) -> tuple[set[str], set[str]]:
    """(bound, loaded) names of a module, roughly (enough to see a dependency)."""
    bound, loaded = set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            (bound if isinstance(node.ctx, (ast.Store, ast.Del)) else loaded).add(node.id)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            bound.add(node.name)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            for a in node.names:
                bound.add((a.asname or a.name).split(".")[0])
    return bound, loaded


def _glue_calls(tree):
    for node in ast.walk(tree):
        if (isinstance(node, ast.Expr) and isinstance(node.value, ast.Call)
                and isinstance(node.value.func, ast.Name) and node.value.func.id == "glue"):
            call = node.value
            if call.args and isinstance(call.args[0], ast.Constant):
                yield node, call.args[0].value, call.args[1]


def _is_backing(stmt) -> bool:
    """An ``assert`` or a bare ``reference.quoted(...)`` / ``quoted(...)`` call."""
    if isinstance(stmt, ast.Assert):
        return True
    if isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Call):
        f = stmt.value.func
        return (isinstance(f, ast.Attribute) and f.attr == "quoted") or (isinstance(f, ast.Name) and f.id == "quoted")
    return False


def convert(nb: dict) -> list[str]:
    """Convert *nb* in place; return the problems that stop the conversion (empty: done)."""
    cells = nb["cells"]
    # 1. the keys and their format specs, from the markdown
    specs: dict[str, list[str | None]] = {}
    for c in cells:
        if c["cell_type"] == "markdown":
            for key, spec in GLUE_ROLE.findall(_src(c)):
                spec = spec or None
                specs.setdefault(key, [])
                if spec not in specs[key]:
                    specs[key].append(spec)
    if not specs:
        return []

    def var(key, spec):
        i = specs[key].index(spec)
        return key if i == 0 else f"{key}__{i}"

    # 2. move glue cells before the first markdown cell that shows one of their keys
    problems = []
    i = 0
    while i < len(cells):
        c = cells[i]
        if c["cell_type"] != "code" or "glue(" not in _src(c):
            i += 1
            continue
        src = _src(c)
        tree = ast.parse(src)
        keys = [k for _, k, _ in _glue_calls(tree)]
        first_md = min((j for j, d in enumerate(cells[:i]) if d["cell_type"] == "markdown"
                        and any(m[0] in keys for m in GLUE_ROLE.findall(_src(d)))), default=None)
        if first_md is None:
            i += 1
            continue
        between = [d for d in cells[first_md + 1:i] if d["cell_type"] == "code"]
        b_cell, l_cell = _names(tree)
        for d in between:
            if _hidden(d) and not _src(d).strip():
                continue
            b, l = _names(ast.parse(_src(d)))
            clash = ((b & l_cell) | (l & b_cell)) - {"glue"}
            if clash:
                problems.append(f"glue of {keys} comes after a code cell that binds or reads {sorted(clash)}"
                                " (move it before its text by hand)")
        if problems:
            return problems
        # split: backing statements stay, the rest moves
        lines = src.splitlines(keepends=True)
        stay, move = [], []
        body = tree.body
        for k, stmt in enumerate(body):
            start = body[k - 1].end_lineno if k else 0     # comments and blank lines go with
            end = stmt.end_lineno                          # the statement below them
            chunk = "".join(lines[start:end])
            (stay if _is_backing(stmt) else move).append(chunk)
        tail = "".join(lines[body[-1].end_lineno:]) if body else ""
        if tail.strip():
            move.append(tail)
        moved = dict(c, source=[])
        moved["metadata"] = json.loads(json.dumps(c.get("metadata", {})))
        moved_src = "".join(move).replace("prose numbers of the cell above", "prose numbers of the text below")
        _set_src(moved, moved_src)
        if "id" in c:
            moved["id"] = c["id"] + "-eval"
        cells.insert(first_md, moved)
        i += 1          # the original cell moved one down
        if stay:
            _set_src(cells[i], "".join(stay))
            i += 1
        else:
            del cells[i]
    # 3. glue calls -> assignments, roles -> eval
    for c in cells:
        if c["cell_type"] == "code" and "glue" in _src(c):
            src = IMPORT.sub("", _src(c))
            tree = ast.parse(src)
            lines = src.splitlines(keepends=True)
            edits = []
            for node, key, expr in _glue_calls(tree):
                e = ast.get_source_segment(src, expr)
                if "\n" in e:
                    e = " ".join(part.strip() for part in e.splitlines())
                new = []
                if key not in specs:        # glued but never shown: a plain variable
                    new.append(f"{key} = {e}\n")
                for spec in specs.get(key, []):
                    rhs = f"format({e}, {spec!r})" if spec else f"str({e})"
                    new.append(f"{var(key, spec)} = {rhs}\n")
                edits.append((node.lineno - 1, node.end_lineno, "".join(new)))
            for start, end, new in sorted(edits, reverse=True):
                lines[start:end] = [new]
            _set_src(c, "".join(lines))
        elif c["cell_type"] == "markdown":
            s = _src(c)
            t = GLUE_ROLE.sub(lambda m: "{eval}`" + var(m.group(1), m.group(2) or None) + "`", s)
            if t != s:
                _set_src(c, t)
    return []


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    check = "--check" in args
    rc = 0
    for a in [a for a in args if a != "--check"]:
        p = Path(a)
        nb = json.loads(p.read_text(encoding="utf-8"))
        uses = any(GLUE_ROLE.search(_src(c)) for c in nb["cells"] if c["cell_type"] == "markdown")
        if check:
            if uses:
                print(f"{p}: still uses {{glue}}")
                rc = 1
            continue
        problems = convert(nb)
        if problems:
            print(f"{p}: not converted:", *problems, sep="\n  ")
            rc = 1
            continue
        if uses:
            p.write_text(json.dumps(nb, indent=1, ensure_ascii=False, sort_keys=True) + "\n", encoding="utf-8")
            print(f"{p}: converted")
    return rc


if __name__ == "__main__":
    sys.exit(main())
