"""Numbers in the notebooks' prose come from code: glued, asserted in a hidden cell, or quoted as printed.

``prose_numbers.unbacked`` lists the decimal numbers of a page's markdown that nothing backs (see its
docstring for the rules).  Every page has none.
"""
import json
import re

import pytest
from prose_numbers import NOTEBOOKS, prose_numbers, unbacked

from tuken import reference


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[nb.name for nb in NOTEBOOKS])
def test_prose_numbers_are_backed(path):
    bad = unbacked(path)
    assert not bad, f"{path.name}: {len(bad)} unbacked prose numbers: {bad}"


def test_quoted_values_are_printed_values():
    """Every ``reference.quoted(...)`` of a hidden cell names numbers typed from the dissertation."""
    n = 0
    for path in NOTEBOOKS:
        for cell in json.loads(path.read_text(encoding="utf-8"))["cells"]:
            for m in re.finditer(r"quoted\(([^)]*)\)", "".join(cell["source"])):
                reference.quoted(*re.findall(r'"([^"]+)"', m.group(1)))
                n += 1
    assert n >= 5


def test_quoted_rejects_a_computed_number():
    assert reference.quoted("46.16", "0.430") is None      # checked, and no output in a hidden cell
    with pytest.raises(ValueError, match="1198.5"):
        reference.quoted("1198.5")      # speed_from_reference_count(2168): computed, not printed


def test_references_and_math_are_not_prose_numbers():
    text = ("Eqs 6.3-6.9 and Tables 6.8-6.11 (Sections 5.5.1, 6.2; Figs 6.1/6.2), erratum E6.4, "
            "`x = 0.25`, $a = 0.513$, {glue:text}`tau:.2f`; ## but 0.38-0.52 s and 1198.5 rpm are numbers")
    assert prose_numbers(text) == ["0.38", "0.52", "1198.5"]
    assert prose_numbers("## 3.3 Combustion\nthe delay is 0.36 s") == ["0.36"]
    assert prose_numbers("r² ≈ 0.85 < 0.88 and SE ≈ 8.1 > 6.4 BHP<br>") == ["0.85", "0.88", "8.1", "6.4"]


def test_a_hidden_cell_backs_the_numbers_it_asserts(tmp_path):
    cells = [{"cell_type": "markdown", "metadata": {}, "source": ["2168 is 1198.5 rpm; the text says 0.36 s."]},
             {"cell_type": "code", "metadata": {"tags": ["remove-cell"]}, "outputs": [],
              "source": ["assert round(f(2168), 1) == 1198.5\n", 'reference.quoted("0.36")']},
             {"cell_type": "markdown", "metadata": {}, "source": ["and 0.43 s here"]},
             {"cell_type": "code", "metadata": {}, "outputs": [], "source": ["x = 0.43"]}]
    path = tmp_path / "page.ipynb"
    path.write_text(json.dumps({"cells": cells}))
    assert unbacked(path) == [(2, "0.43")]      # a visible cell does not back prose


def test_only_asserts_and_quotations_back_a_number(tmp_path):
    cells = [{"cell_type": "markdown", "metadata": {}, "source": ["the delay is 0.42 s, the gain 1.32, the SE 8.1"]},
             {"cell_type": "code", "metadata": {"tags": ["remove-cell"]}, "outputs": [],
              "source": ["# the delay is 0.42 s\n", "_gain = 1.32\n", "assert (\n", "    round(se, 1)\n",
                         "    == 8.1\n", ")\n"]}]
    path = tmp_path / "page.ipynb"
    path.write_text(json.dumps({"cells": cells}))
    assert unbacked(path) == [(0, "0.42"), (0, "1.32")]     # a comment or an assignment backs nothing


def test_appendix_tables_are_references():
    assert prose_numbers("0.38-0.52 s in Tables B.1, B.2, 6.8 and 6.9; Eq A.21") == ["0.38", "0.52"]


# ----------------------------------------------------------------------------- claims against the scorecard
from prose_numbers import overstated, positive_claims, sources  # noqa: E402

#: claims the check flags that are true of the rows they mean (the check matches whole tables):
#: (notebook, words of the sentence) -> why the claim holds.
REVIEWED = {
    ("ch4_throttle_speed_torque.ipynb", "so Table 6.1's selected model agrees with its own model-1 row"):
        "about the table6.1-model1 rows (printed case-5 model re-identified with model 1): by construction and "
        "consistent; the rows flagged are the simulated cell's models, another group",
    ("ch4_throttle_speed_torque.ipynb", "the noise-free ELS row of Table 4.2 and the noise-free"):
        "the summary's 'Reproduced' item names its Table 4.2 rows (the noise-free ELS row, the PMF denominators "
        "at every level, the noise-free PMF SSE), all reproduced; the other Table 4.2 rows are in the "
        "'Inconclusive' and 'Not reproduced' items",
}

#: overstated claims that the issue lists on pages this change does not own (fixed by their owners):
#: (notebook, words of the sentence) -> what the scorecard says.  The test fails when one is fixed
#: (then remove it here) or when a new one appears.
PENDING: dict = {}


@pytest.fixture(scope="module")
def card():
    from tuken.scorecard import collect_cached
    return collect_cached()


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[nb.name for nb in NOTEBOOKS])
def test_claims_say_what_the_scorecard_says(path, card):
    """A sentence that says rows of an equation or table are reproduced, hold, match or agree (without
    a denial or a condition) names rows the scorecard scores so: reproduced (or true by construction)
    for "reproduced", at least consistent for "holds", "matches", "agrees"."""
    found = overstated(path, card)
    known = {k: v for k, v in {**REVIEWED, **PENDING}.items() if k[0] == path.name}
    unexplained = [(i, s, bad[:4]) for i, s, bad in found if not any(words in s for (_, words) in known)]
    assert not unexplained, "\n".join(f"cell {i}: {s!r}: {bad}" for i, s, bad in unexplained)
    for (_, words) in known:
        assert any(words in s for _, s, _ in found), f"{path.name}: {words!r} no longer flagged: update the lists"


def test_the_claim_check_fails_on_the_chapter_5_sentence_it_was_written_for(card, tmp_path):
    """Chapter 5 said a plant inside the rounding of Eq 6.10 reproduces all of Eqs 6.12-6.17 to the
    printed digits; the scorecard marks several of their coefficients not reproduced."""
    old = ("A plant that lies inside the printed rounding of Eq 6.10 reproduces **all** of Eqs 6.12-6.17 to the "
           "printed\ndigits (found by least squares; shown here as evidence that the printed\ndesigns are "
           "consistent with Eq 6.10, not used in any table):")
    cells = [{"cell_type": "markdown", "metadata": {}, "source": [old]}]
    path = tmp_path / "page.ipynb"
    path.write_text(json.dumps({"cells": cells}))
    found = overstated(path, card)
    assert len(found) == 1 and any("eq6.12-6.14-origin-observer" in b and "not reproduced" in b for b in found[0][2])


def test_claims_and_their_sources_are_parsed():
    assert sources("Eqs 6.12-6.14 and Table 6.13, Tables 6.5-6.7") == {
        "Eq 6.12", "Eq 6.13", "Eq 6.14", "Table 6.13", "Table 6.5", "Table 6.6", "Table 6.7"}
    assert [s for s, _ in positive_claims("Eqs 6.3-6.9 are reproduced. Eq 6.13 is not reproduced. "
                                          "If tau were 0.25 s, Eq 6.9 would match. The zero-order-hold "
                                          "of Eq 4.35 is a model.")] == ["Eqs 6.3-6.9 are reproduced."]
