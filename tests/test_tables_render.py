"""Layout of the comparison tables (tuken.tables): compact, collapsed when long, no
engineering-note ids in the reader's text."""
import re

from tuken.scorecard import Comparison, ComparisonTable
from tuken.tables import COLLAPSE_AFTER, split_provenance


def _visible(html):
    """Text outside closed <details> bodies (what a reader sees without opening anything)."""
    html = re.sub(r"<details[^>]*>\s*<summary>(.*?)</summary>.*?</details>", r"\1", html, flags=re.S)
    return re.sub(r"<[^>]+>", " ", html)


def test_shared_reason_once_details_per_row_and_ids_in_provenance():
    rows = [Comparison("Eq 6.9", f"t{i}", 1.0 + i, 1.0 + i + 1e-4 * i, 1e-3,
                       reason=f"Eq 6.1 with tau = 0.30 s (F1), a_o = a (F2) [rounding band {i}..{i + 1}]")
            for i in range(4)]
    rows.append(Comparison("Eq 6.9", "t9", 2.0, 3.0, 1e-3, reason="a misprint (finding S18)"))
    html = ComparisonTable("Eqs 6.7-6.9: a design (finding F4)", rows)._repr_html_()
    text = _visible(html)
    assert text.count("tau = 0.30 s") == 1                       # the shared reason, once
    assert "rounding band 2..3" in text and "a misprint" in text  # row detail and footnote
    assert not re.search(r"\b(F1|F2|F4|S18)\b", text)             # ids only for maintainers,
    assert "<!-- provenance" in html and "S18" in html             # in an HTML comment
    assert html.count("tk-badge") == 5 and "not reproduced" in html and "reproduced" in html
    assert "<th>Δ</th>" in html and "tk-scroll" in html


def test_long_tables_are_collapsed_behind_a_summary_line():
    rows = [Comparison("Table 4.2", f"row {i}", 1.0, 1.0 + (i % 3) * 0.01, 0.01) for i in range(COLLAPSE_AFTER + 1)]
    html = ComparisonTable("Table 4.2", rows)._repr_html_()
    summary = re.search(r"<summary>(.*?)</summary>", html).group(1)
    c = ComparisonTable("Table 4.2", rows).counts()
    assert f"{len(rows)} items" in summary and f"{c['reproduced']} reproduced" in summary
    short = ComparisonTable("Table 4.2", rows[:COLLAPSE_AFTER])._repr_html_()
    assert "<details class=\"tk-details\"" not in short


def test_split_provenance():
    assert split_provenance("ENGINE's plant (finding F6).") == ("ENGINE's plant.", ["F6"])
    assert split_provenance("observer (F2, F6) here") == ("observer here", ["F2", "F6"])
    assert split_provenance("see Eq 6.1 and Fig 6.4") == ("see Eq 6.1 and Fig 6.4", [])
    assert split_provenance("falls with speed (finding 2); in the cell") == ("falls with speed; in the cell",
                                                                              ["finding 2"])
    assert split_provenance("(ZOH gives 0.0865; F6) x") == ("(ZOH gives 0.0865) x", ["F6"])
