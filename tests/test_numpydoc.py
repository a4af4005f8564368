"""The public API below the report layer carries numpydoc sections.

Read from the source with :mod:`ast`: every public function and method of the modules listed
has a ``Parameters`` section when it takes arguments and a ``Returns`` (or ``Yields``) section
when it returns a value (properties excepted); every public class whose constructor takes
arguments documents them in a ``Parameters`` section.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "tuken"
COVERED = ("cell.py", "cycle.py", "schedule.py", "epa.py", "poly.py", "plant", "hardware", "strategies", "run")


def _files():
    for entry in COVERED:
        p = ROOT / entry
        yield from (sorted(p.rglob("*.py")) if p.is_dir() else [p])


def _is_property(fn) -> bool:
    return any(isinstance(d, ast.Name) and d.id in ("property", "cached_property")
               or isinstance(d, ast.Attribute) and d.attr in ("setter", "getter") for d in fn.decorator_list)


def _returns_value(fn) -> bool:
    inner = {id(n) for child in ast.walk(fn) if child is not fn
             and isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)) for n in ast.walk(child)}
    return any(isinstance(n, ast.Return) and n.value is not None and id(n) not in inner for n in ast.walk(fn))


def missing_sections(path: Path) -> list[str]:
    out = []

    def visit(body, prefix=""):
        for n in body:
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if n.name.startswith("_"):
                    continue
                doc = ast.get_docstring(n) or ""
                args = [a.arg for a in n.args.posonlyargs + n.args.args + n.args.kwonlyargs
                        if a.arg not in ("self", "cls")] + ([n.args.vararg.arg] if n.args.vararg else []) \
                    + ([n.args.kwarg.arg] if n.args.kwarg else [])
                if args and "Parameters" not in doc:
                    out.append(f"{prefix}{n.name}: no Parameters section")
                if not _is_property(n) and _returns_value(n) and not ("Returns" in doc or "Yields" in doc):
                    out.append(f"{prefix}{n.name}: no Returns section")
            elif isinstance(n, ast.ClassDef) and not n.name.startswith("_"):
                init = [m for m in n.body if isinstance(m, ast.FunctionDef) and m.name == "__init__"]
                if init and len(init[0].args.args) + len(init[0].args.kwonlyargs) > 1 \
                        and "Parameters" not in (ast.get_docstring(n) or ""):
                    out.append(f"class {n.name}: no Parameters section")
                visit(n.body, n.name + ".")

    visit(ast.parse(path.read_text(encoding="utf-8")).body)
    return out


@pytest.mark.parametrize("path", list(_files()), ids=lambda p: str(p.relative_to(ROOT)))
def test_public_api_has_numpydoc_sections(path):
    missing = missing_sections(path)
    assert not missing, f"{path.relative_to(ROOT.parent)}:\n" + "\n".join(missing)


def test_the_check_sees_a_missing_section(tmp_path):
    p = tmp_path / "m.py"
    p.write_text('def f(x):\n    """Doc."""\n    return x\n\n\nclass C:\n    def __init__(self, a):\n        pass\n')
    assert missing_sections(p) == ["f: no Parameters section", "f: no Returns section", "class C: no Parameters section"]
