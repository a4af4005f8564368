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
    assert reference.quoted("46.16", "0.430") == ("46.16", "0.430")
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
