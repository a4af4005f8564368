"""Numbers in the notebooks' prose come from code: glued, asserted in a hidden cell, or quoted as printed.

``prose_numbers.unbacked`` lists the decimal numbers of a page's markdown that nothing backs (see its
docstring for the rules).  Pages brought under the rule must stay at zero; the pages not yet converted
may not gain a single unbacked number (the ceilings below only go down).
"""
import json
import re

import pytest
from prose_numbers import NOTEBOOKS, prose_numbers, unbacked

from tuken import reference

#: unbacked prose numbers allowed per page (0 = fully backed); lower a ceiling when a page is converted
CEILING = {
    "appendix_a_regressions.ipynb": 0,
    "appendix_b_tables.ipynb": 0,
    "ch7_conclusions.ipynb": 0,
    "scorecard.ipynb": 0,
    "ch3_system_modelling.ipynb": 0,
    "ch4_parameter_estimation.ipynb": 0,
    "ch5_1_epa_cycle.ipynb": 0,
    "ch5_controller_design.ipynb": 0,
    "ch6_1_self_tuning.ipynb": 89,
    "ch6_2_adaptive_comparison.ipynb": 19,
    "errata.ipynb": 117,
    # pages added after the rule, not yet converted (grid values and printed inputs in their prose)
    "ch8_robustness.ipynb": 14,
    "toolkit_own_data.ipynb": 6,
}


def test_every_notebook_has_a_ceiling():
    assert {nb.name for nb in NOTEBOOKS} == set(CEILING)


def test_every_glued_key_is_defined():
    """A ``{glue:text}`key`` role needs a ``glue("key", ...)`` call in a code cell of the same page (the book
    build fails otherwise; this finds it without building)."""
    for path in NOTEBOOKS:
        cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
        used, defined = set(), set()
        for cell in cells:
            text = "".join(cell["source"])
            if cell["cell_type"] == "markdown":
                used |= {m.split(":")[0] for m in re.findall(r"\{glue(?::\w+)?\}`([^`]+)`", text)}
            else:
                defined |= set(re.findall(r"""\bglue\(\s*["']([^"']+)["']""", text))
        assert used <= defined, f"{path.name}: glued but never defined: {sorted(used - defined)}"


@pytest.mark.parametrize("name", sorted(CEILING))
def test_prose_numbers_are_backed(name):
    path = next(nb for nb in NOTEBOOKS if nb.name == name)
    bad = unbacked(path)
    assert len(bad) <= CEILING[name], f"{name}: {len(bad)} unbacked prose numbers (ceiling {CEILING[name]}): {bad}"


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


def test_a_hidden_cell_backs_the_numbers_it_asserts(tmp_path):
    cells = [{"cell_type": "markdown", "metadata": {}, "source": ["2168 is 1198.5 rpm; the text says 0.36 s."]},
             {"cell_type": "code", "metadata": {"tags": ["remove-cell"]}, "outputs": [],
              "source": ["assert round(f(2168), 1) == 1198.5\n", 'reference.quoted("0.36")']},
             {"cell_type": "markdown", "metadata": {}, "source": ["and 0.43 s here"]},
             {"cell_type": "code", "metadata": {}, "outputs": [], "source": ["x = 0.43"]}]
    path = tmp_path / "page.ipynb"
    path.write_text(json.dumps({"cells": cells}))
    assert unbacked(path) == [(2, "0.43")]      # a visible cell does not back prose

