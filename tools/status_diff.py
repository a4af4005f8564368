"""Per-row status diff of the scorecard against commit 58048c7 (issue 24's starting point).

``python tools/status_diff.py [--out book/status_diff_58048c7.csv]`` reads the statuses of every
row at 58048c7 (``tools/data/scorecard_statuses_58048c7.json``, written by that commit's code:
``{"group#index": status}``), collects the current scorecard (cached, :func:`tuken.scorecard.collect_cached`)
and writes one CSV line per row whose status changed: id, old status, new status, why.  A row
that is now a reading of another row has the new status ``not counted``.  It also prints both
sets of totals.  Changes of the Chapter 6 rows include those of the Chapter 6 code merged since
(the listing configuration), not only those of the scoring rules.
"""
from __future__ import annotations

import argparse
import csv
import json
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BASE = ROOT / "tools" / "data" / "scorecard_statuses_58048c7.json"
OUT = ROOT / "book" / "status_diff_58048c7.csv"


def why(row, old: str, new: str) -> str:
    """The reason of a change, from the row itself (the rule that moved it first)."""
    if not row.counted:
        return row.reason.split(";")[0] if row.reason else "not counted"
    if new == "inconclusive":
        if row.kind == "campaign" and row.n_computed < 10:
            return f"power rule: {row.n_computed} completed runs (fewer than ten)"
        if row.readings and row.own_status != "inconclusive":
            return "a reading of this number is inconclusive: " + "; ".join(
                f"{r.reading}: {r.own_status}" for r in row.readings)
        p = row.pass_probability
        return f"power rule: a value 20 % off would still pass with probability {p:.2f}"
    if new == "by construction":
        return row.reason.split(";")[0]
    if row.readings and row.own_status != new:
        return "least favourable reading: " + "; ".join(
            f"{r.reading or 'this one'}: {r.own_status}" for r in (row,) + row.readings)
    if "calibration failure" in row.reason:
        return row.reason.split(";")[0]
    text = row.reason[:160] if row.reason else ""
    d = row.deviation
    if d is not None and row.kind != "campaign" and row.fixed_status is None:
        text += f" [deviation {d:.3g}, bound {row.abs_tolerance:.3g}" + (
            f" / {row.consistent_bound:.3g}]" if row.consistent_bound is not None else "]")
    return text or f"{old} -> {new}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(argv)
    from tuken.scorecard import STATUSES, TOTALS, collect_cached
    base = json.loads(BASE.read_text())
    card = collect_cached()
    ids = card.ids()
    lines = []
    for rid in sorted(set(base) | set(ids), key=lambda r: (r.split("#")[0], int(r.split("#")[1]))):
        old = base.get(rid, "(new row)")
        row = ids.get(rid)
        new = "(removed)" if row is None else (row.status if row.counted else "not counted")
        if old != new:
            lines.append((rid, old, new, "" if row is None else why(row, old, new)))
    a.out.parent.mkdir(parents=True, exist_ok=True)
    with a.out.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(("id", "old status", "new status", "why"))
        w.writerows(lines)
    old_tot = Counter(base.values())
    print(f"58048c7: {len(base)} rows: " + " / ".join(f"{old_tot[s]} {s}" for s in STATUSES if old_tot[s]))
    print(f"now: {len(card.counted_rows())} counted rows ({len(ids)} in all): "
          + " / ".join(f"{n} {s}" for s, n in card.counts().items()))
    for name in TOTALS:
        print(f"  {name}: " + " / ".join(f"{n} {s}" for s, n in card.totals()[name].items()))
    print(f"{len(lines)} rows changed status -> {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
