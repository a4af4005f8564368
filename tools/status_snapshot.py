"""Print the status snapshot of scorecard groups as the tests write it (a maintainer's tool).

``python tools/status_snapshot.py GROUP [GROUP ...] [--key item|source-item]`` prints one
``'group': {...},`` block per group, with a set of statuses for a borderline row (its
``possible_statuses``), to paste into the ``EXPECTED`` dict of a chapter test or of
``tests/test_status_snapshots.py``.  It changes no file.
"""
from __future__ import annotations

import argparse
import importlib

from tuken.reproduce import MODULES

ABBREV = {"reproduced": "R", "consistent": "P", "not reproduced": "N", "by construction": "B",
          "inconclusive": "I"}


def table(name: str):
    for modname in MODULES:
        mod = importlib.import_module(modname)
        if name in mod.TABLES:
            return mod.TABLES[name]()
    raise SystemExit(f"no group {name!r} in {MODULES}")


def block(name: str, key: str = "item") -> str:
    lines = [f"    {name!r}: {{"]
    for r in table(name):
        k = repr(r.item) if key == "item" else repr((r.source, r.item))
        if (r.borderline_reason or r.kind == "monte-carlo" and r.borderline) and len(r.possible_statuses) > 1:
            want = "{" + ", ".join(ABBREV[s] for s in sorted(r.possible_statuses)) + "}"
        else:
            want = ABBREV[r.status]
        lines.append(f"        {k}: {want},")
    lines.append("    },")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("groups", nargs="+")
    ap.add_argument("--key", choices=("item", "source-item"), default="item")
    a = ap.parse_args(argv)
    for g in a.groups:
        print(block(g, a.key))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
