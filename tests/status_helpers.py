"""Status snapshots that respect borderline rows: a borderline row is expected as one of two statuses."""

B = "by construction"


def assert_statuses(table, expected: dict, key=lambda r: r.item) -> None:
    """Every row of ``table`` has its expected status; a set of statuses (a borderline row) accepts any
    of them, and such a row must be flagged borderline in ``tuken/reproduce/_rules.py`` (``BORDERLINE``,
    which sets ``borderline_reason``), not merely found near its bound by the status rule; a Monte
    Carlo row may also be borderline by the rule that it lies within two Monte Carlo standard errors
    of a boundary (:attr:`tuken.comparison.Comparison.borderline`)."""
    got = {key(r): r for r in table}
    assert set(got) == set(expected), sorted(set(got) ^ set(expected))
    wrong = {}
    for item, want in expected.items():
        row = got[item]
        if isinstance(want, (set, frozenset)):
            known = row.borderline_reason or (row.kind == "monte-carlo" and row.borderline)
            if not known or row.status not in want:
                wrong[item] = (row.status, sorted(want), row.borderline)
        elif row.status != want:
            wrong[item] = (row.status, want)
    assert not wrong, wrong
