"""The package's import graph keeps the layering the README states.

Every ``import`` and ``from ... import`` of every module of ``tuken`` (module level and inside
functions, read from the source with :mod:`ast`, never by importing) must go to a module of the
same layer entry or of a lower layer in :data:`LAYERS`; and the graph of modules has no cycle.
A layer entry names a subpackage or module of ``tuken`` (``"plant"``, ``"tables"``); a
module belongs to the longest entry that is a prefix of its dotted name.

The same holds for packages: the graph whose nodes are the top-level modules and subpackages of
``tuken`` (``plots``, ``reproduce``, ``comparison``), with an arrow wherever a module of one imports a
module of the other, has no cycle, and no layer entry splits a subpackage into two layers (a
module ``plots.tables`` below ``comparison`` with ``plots`` above ``reproduce`` would be a circle
between packages that the file-level checks do not see).
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "tuken"

#: lowest first.  Entries of one tuple are siblings: neither may import the other.
LAYERS = (
    ("",),                                          # tuken/__init__.py: the version
    ("text", "memo"),                               # the number formatter, the provenance splitter;
                                                    # the on-disk cache of results
    ("cell", "poly", "reference", "data", "pool", "statistics"),  # the cell interface and safety stops;
                                                    # polynomials; printed data; executors; Eqs 5.2-5.4, 6.21-6.22
    ("schedule",),                                  # the EPA schedule file
    ("cycle",),                                     # the reference cycle, the engine
    ("epa",),                                       # its validation (Table 5.1, 40 CFR 1065)
    ("plant",),                                     # the simulated engine and dynamometer
    ("hardware",),                                  # the TestCell, its drivers, the safety layer
    ("ident",),                                     # identification (Chapter 4); calibrating the cell by it
    ("design",),                                    # controller design (Chapter 5)
    ("strategies",),                                # the control strategies (Chapter 6)
    ("run",),                                       # one cycle, campaigns, the results cache
    ("study",),                                     # plant-variation studies
    ("tables",),                                    # the comparison-table layout (HTML, no data)
    ("comparison",),                                # printed-against-computed rows and their rules
    ("reproduce",),                                 # one function per reproduced table
    ("plots",),                                     # the book's figures
    ("widgets", "scorecard"),                       # interactive widgets; the scorecard of every row
    ("cli", "__main__"),                            # the command line
)


def _modules(root: Path = ROOT) -> dict[str, Path]:
    out = {}
    for p in sorted(root.rglob("*.py")):
        parts = p.relative_to(root).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _imports(name: str, path: Path, modules: dict) -> set[str]:
    """Modules of the package that ``name`` imports (names relative to ``tuken``, '' = the root)."""
    is_pkg = path.name == "__init__.py"
    here = name.split(".") if name else []
    pkg = here if is_pkg else here[:-1]
    found = set()

    def add(dotted: list[str]):
        target = ".".join(dotted)
        while target not in modules and "." in target:
            target = target.rsplit(".", 1)[0]
        if target in modules or target == "":
            found.add(target)

    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name == "tuken" or a.name.startswith("tuken."):
                    add(a.name.split(".")[1:])
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[:len(pkg) - (node.level - 1)]
                mod = base + (node.module.split(".") if node.module else [])
            elif node.module and (node.module == "tuken" or node.module.startswith("tuken.")):
                mod = node.module.split(".")[1:]
            else:
                continue
            for a in node.names:
                sub = ".".join(mod + [a.name])
                add(mod + [a.name] if sub in modules else mod)
    found.discard(name)
    return found


def _layer(name: str) -> tuple[int, str]:
    best = None
    for rank, entries in enumerate(LAYERS):
        for e in entries:
            if e == "" and name == "" or e and (name == e or name.startswith(e + ".")):
                if best is None or len(e) > len(best[1]):
                    best = (rank, e)
    if best is None:
        raise AssertionError(f"tuken.{name} belongs to no layer of tests/test_layers.py::LAYERS")
    return best


def _full(name: str) -> str:
    return "tuken" + (f".{name}" if name else "")


def layer_violations(root: Path = ROOT) -> list[str]:
    """One line per import that goes up, or sideways to a sibling layer entry."""
    modules = _modules(root)
    bad = []
    for name, path in modules.items():
        rank, entry = _layer(name)
        for target in sorted(_imports(name, path, modules)):
            trank, tentry = _layer(target)
            if tentry == entry or trank < rank:
                continue
            side = "a sibling layer" if trank == rank else "a higher layer"
            bad.append(f"{path.relative_to(root.parent)}: {_full(name)} imports {_full(target)}, "
                       f"{side} ({tentry or 'tuken'!r} is not below {entry or 'tuken'!r})")
    return bad


def import_cycles(root: Path = ROOT) -> list[list[str]]:
    """Cycles of the module graph (an import of ``a.b.c`` also runs ``a`` and ``a.b``)."""
    modules = _modules(root)
    graph = {}
    for name, path in modules.items():
        targets = set()
        for t in _imports(name, path, modules):
            targets.add(t)
            parts = t.split(".")
            for i in range(1, len(parts)):
                anc = ".".join(parts[:i])
                if not (name == anc or name.startswith(anc + ".")):
                    targets.add(anc)
        graph[name] = targets - {name}
    # Tarjan's strongly connected components
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(_full(c) for c in comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _top(name: str) -> str:
    return name.split(".", 1)[0]


def package_graph(root: Path = ROOT) -> dict[str, set[str]]:
    """Top-level module or subpackage -> the top-level ones it imports (the root '' left out)."""
    modules = _modules(root)
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        if not name:
            continue
        targets = {_top(t) for t in _imports(name, path, modules) if t}
        graph.setdefault(_top(name), set()).update(targets - {_top(name)})
    return graph


def package_cycles(root: Path = ROOT) -> list[list[str]]:
    """Cycles of :func:`package_graph` (strongly connected components of more than one node)."""
    graph = package_graph(root)
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(_full(c) for c in comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def split_packages(root: Path = ROOT) -> list[str]:
    """Subpackages whose modules sit in more than one layer."""
    modules = _modules(root)
    ranks: dict[str, set[int]] = {}
    for name in modules:
        if name:
            ranks.setdefault(_top(name), set()).add(_layer(name)[0])
    return sorted(_full(p) for p, r in ranks.items() if len(r) > 1)


def test_every_module_belongs_to_a_layer():
    for name in _modules():
        _layer(name)


def test_no_import_goes_up_a_layer():
    bad = layer_violations()
    assert not bad, "imports against the layer order:\n" + "\n".join(bad)


def test_no_import_cycle():
    cycles = import_cycles()
    assert not cycles, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def test_the_checks_see_an_upward_import_inside_a_function(tmp_path):
    pkg = tmp_path / "tuken"
    for rel, text in {"__init__.py": "", "cycle.py": "def f():\n    from .run import x\n",
                      "run/__init__.py": "from ..cycle import f\n"}.items():
        (pkg / rel).parent.mkdir(parents=True, exist_ok=True)
        (pkg / rel).write_text(text)
    bad = layer_violations(pkg)
    assert len(bad) == 1 and "tuken.cycle imports tuken.run, a higher layer" in bad[0]
    assert import_cycles(pkg) == [["tuken.cycle", "tuken.run"]]


def test_no_import_cycle_between_packages():
    cycles = package_cycles()
    assert not cycles, "import cycles between packages:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def test_no_layer_entry_splits_a_package():
    split = split_packages()
    assert not split, f"packages whose modules sit in two layers of LAYERS: {split}"


def test_the_package_checks_see_a_circle_the_file_checks_miss(tmp_path):
    # the shape of 58048c7: comparison -> plots.tables; plots.figs -> reproduce -> comparison
    pkg = tmp_path / "tuken"
    for rel, text in {"__init__.py": "", "comparison.py": "from .plots.tables import f\n",
                      "plots/__init__.py": "", "plots/tables.py": "def f():\n    pass\n",
                      "plots/figs.py": "from ..reproduce import g\n",
                      "reproduce/__init__.py": "from ..comparison import f\ng = f\n"}.items():
        (pkg / rel).parent.mkdir(parents=True, exist_ok=True)
        (pkg / rel).write_text(text)
    assert import_cycles(pkg) == []                     # no cycle of files
    assert package_cycles(pkg) == [["tuken.comparison", "tuken.plots", "tuken.reproduce"]]


@pytest.mark.parametrize("entry", [e for layer in LAYERS for e in layer if e])
def test_every_layer_entry_exists(entry):
    assert entry in _modules() or any(m.startswith(entry + ".") for m in _modules()), entry
