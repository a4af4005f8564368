"""Errata of the dissertation (tuken.reproduce.errata) and the Appendix C map.

Each erratum's computed evidence is asserted with its size, so a change in the package
(or in the typed reference data) that makes an erratum disappear or change fails here.
"""
import dataclasses
import importlib
import numbers
import re
from pathlib import Path

import numpy as np
import pytest
from prose_numbers import prose_numbers

from tuken import reference
from tuken.reproduce import errata as E
from tuken.scorecard import ComparisonTable

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def ev():
    """Every computed evidence, once (about 3 s)."""
    return {e.id: e.compute() for e in E.ERRATA if e.evidence}


# ------------------------------------------------------------------ the catalogue
def test_catalogue_is_well_formed():
    ids = [e.id for e in E.ERRATA]
    assert len(ids) == len(set(ids))
    for e in E.ERRATA:
        assert e.kind in E.KINDS and e.chapter in E.CHAPTERS
        assert e.where and e.summary and e.printed and e.holds
        assert e.id.startswith("E" + e.chapter) or (e.chapter in "ABC" and e.id.startswith("E" + e.chapter))
        if e.evidence:
            assert callable(getattr(E, e.evidence)), e.evidence
    counts = E.counts_by_kind()
    assert sum(counts.values()) == len(E.ERRATA) and all(v >= 5 for v in counts.values())
    assert {e.chapter for e in E.ERRATA} == set(E.CHAPTERS)
    assert sum(1 for e in E.ERRATA if e.evidence) >= 35


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="kind"):
        E.Erratum("X", "3", "w", "typo", "s", "p", "h")
    with pytest.raises(ValueError, match="chapter"):
        E.Erratum("X", "9", "w", "misprint", "s", "p", "h")
    with pytest.raises(ValueError, match="chapter"):
        E.errata(chapter="7")
    with pytest.raises(KeyError, match="no erratum"):
        E.by_id("E9.9")
    assert E.evidence("E4.3") is None   # a textual erratum


def test_catalogue_data_is_checked_when_read():
    """The catalogue is data (tuken/data/errata/*.toml): a malformed entry names its file, and evidence
    can be registered only for an erratum the data hold, before the catalogue is read."""
    from tuken.reproduce.errata import catalogue as C
    good = {"id": "E3.9", "kind": "misprint", "where": "w", "summary": "s", "printed": "p", "holds": "h"}
    assert C._entry(good, "3", "ch3.toml").evidence is None
    with pytest.raises(ValueError, match=r"ch3\.toml: erratum E3\.9: unknown fields \['evidnce'\]"):
        C._entry({**good, "evidnce": "f"}, "3", "ch3.toml")
    with pytest.raises(ValueError, match=r"ch3\.toml: erratum E3\.9: missing fields \['holds'\]"):
        C._entry({k: v for k, v in good.items() if k != "holds"}, "3", "ch3.toml")
    with pytest.raises(RuntimeError, match="after the catalogue was loaded"):
        C.evidence_for("E3.9")(lambda: None)
    # every evidence function is registered for exactly one erratum, and the package exports it
    names = [e.evidence for e in E.ERRATA if e.evidence]
    assert len(names) == len(set(names)) == len(C._FUNCTIONS)
    assert all(getattr(E, n) is C._FUNCTIONS[n] for n in names)
    # an installed package carries the data files
    pyproject = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert '"data/errata/*.toml"' in pyproject


def test_summary_table_renders():
    s = E.summary()
    assert len(s.rows) == len(E.ERRATA)
    md = s.to_markdown()
    assert md.count("\n") == len(E.ERRATA) + 1 and "| E5.1 |" in md
    assert s._repr_html_().count("<tr>") == len(E.ERRATA) + 1
    assert len(E.summary("6").rows) == len(E.errata(chapter="6"))
    assert "evidence_eq_5_3" in E.by_id("E5.1").to_markdown()


def test_every_evidence_confirms_its_erratum(ev):
    for ident, r in ev.items():
        if isinstance(r, ComparisonTable):
            assert r.counts()["not reproduced"] + r.counts()["consistent"] > 0, ident
        else:
            assert r.holds, (ident, str(r))
            assert r.to_text().startswith(r.title) and "<table" in r._repr_html_()


def test_scorecard_tables():
    for name, fn in E.TABLES.items():
        t = fn()
        assert isinstance(t, ComparisonTable) and len(t) > 0, name


# ------------------------------------------------------------------ the numbers of the catalogue's text
def _text_numbers(e) -> list[str]:
    """The decimal numbers of an entry's text, by the prose-number rules of the notebooks
    (references and inline code are not numbers), and also when a unit letter or a variable
    follows them (1.30x, 1.601j, 0.988z, 0.6861e-3)."""
    text = " ; ".join((e.where, e.summary, e.printed, e.holds)).replace("<", " lt ").replace(">", " gt ")  # no HTML
    return prose_numbers(re.sub(r"(\d)(?=[xjz](?![A-Za-z])|e[-+]?\d)", r"\1 ", text))


def _shown_values(result) -> list[float]:
    """Every number an evidence result shows: an Evidence's values (and t-test rows), a table's
    printed and computed columns; complex numbers by real part, imaginary part and modulus."""
    out: list[float] = []

    def add(x):
        if isinstance(x, (bool, np.bool_, str)) or x is None:
            return
        if isinstance(x, (complex, np.complexfloating)):
            out.extend((x.real, x.imag, abs(x)))
        elif isinstance(x, (numbers.Number, np.number)):
            out.append(float(x))
        elif isinstance(x, (tuple, list, np.ndarray)):
            for y in x:
                add(y)
    if isinstance(result, ComparisonTable):
        add([(r.printed, r.computed) for r in result])
    elif result is not None:
        add([v for _, v in result.values])
        add(list(getattr(result, "rows", ())))
    return out


def catalogue_number_problems(e, result) -> list[str]:
    """Why the decimal numbers of entry ``e`` are not backed: each must be listed in ``e.quoted``
    (and typed as printed in tuken/data/printed) or equal, at the precision written, a value that
    its evidence ``result`` shows.  Empty when every number is backed."""
    problems = []
    nums = _text_numbers(e)
    try:
        reference.quoted(*e.quoted)
    except ValueError as exc:
        problems.append(f"{e.id}: quoted {exc}")
    problems += [f"{e.id}: quoted {q} does not occur in the text" for q in e.quoted if q not in nums]
    shown = np.abs(_shown_values(result))
    for n in nums:
        if n in e.quoted:
            continue
        half = 0.5 * 10.0 ** -len(n.split(".")[1])
        if not np.any(np.abs(shown - float(n)) <= half * (1 + 1e-9)):
            problems.append(f"{e.id}: {n} is neither quoted nor a value its evidence shows "
                            f"({'textual erratum' if result is None else e.evidence})")
    return problems


def test_catalogue_numbers_are_printed_or_computed(ev):
    """The errata page renders the catalogue's text by code, so its numbers are checked here with
    the force of the notebooks' prose-number rule: quoted printed values or the evidence's own."""
    problems = [p for e in E.ERRATA for p in catalogue_number_problems(e, ev.get(e.id))]
    assert not problems, problems
    assert sum(len(_text_numbers(e)) for e in E.ERRATA) > 150


def test_a_wrong_catalogue_number_fails(ev):
    """The check above fails for a computed number edited to a wrong value, for a printed number
    edited away from its typed value, and for a quotation of a computed number."""
    e31 = E.by_id("E3.1")
    assert catalogue_number_problems(e31, ev["E3.1"]) == []
    wrong = dataclasses.replace(e31, holds=e31.holds.replace("311.8", "311.9"))
    assert catalogue_number_problems(wrong, ev["E3.1"]) == [
        "E3.1: 311.9 is neither quoted nor a value its evidence shows (evidence_table_3_1)"]
    e67 = E.by_id("E6.7")
    assert any("0.777" in p for p in catalogue_number_problems(
        dataclasses.replace(e67, holds=e67.holds.replace("0.776", "0.777")), ev["E6.7"]))
    e63 = E.by_id("E6.3")
    misquoted = dataclasses.replace(e63, printed="46.17", quoted=("46.17",))
    assert any("not printed values" in p for p in catalogue_number_problems(misquoted, ev["E6.3"]))
    ec12 = E.by_id("EC.12")
    assert any("not printed values" in p for p in catalogue_number_problems(
        dataclasses.replace(ec12, quoted=ec12.quoted + ("1198.5",)), ev["EC.12"]))
    textual = E.by_id("EC.2")
    assert catalogue_number_problems(dataclasses.replace(textual, quoted=()), None) == [
        "EC.2: 0.95 is neither quoted nor a value its evidence shows (textual erratum)"]


def test_the_page_renders_every_entry_from_the_catalogue():
    """The errata pages (notebooks/errata*.ipynb, one per chapter): each erratum has its heading (the
    catalogue's summary) followed by a code cell that renders the entry from the catalogue (input
    hidden, MyST output); every entry is on exactly one page; no entry text is typed into a page."""
    import json
    cells = [c for nb in sorted((ROOT / "notebooks").glob("errata*.ipynb"))
             for c in json.loads(nb.read_text(encoding="utf-8"))["cells"]]
    seen = []
    for i, c in enumerate(cells):
        m = re.fullmatch(r"###? (E[0-9A-C]+\.\d+): (.*)", "".join(c["source"]))
        if c["cell_type"] != "markdown" or not m:
            continue
        e = E.by_id(m.group(1))
        assert m.group(2) == e.summary, e.id
        j = i + 1
        while "remove-cell" in cells[j]["metadata"].get("tags", []):
            j += 1
        entry = cells[j]
        assert "".join(entry["source"]) == f"E.by_id({e.id!r})", e.id
        assert "remove-input" in entry["metadata"]["tags"], e.id
        assert entry["metadata"]["mystnb"] == {"markdown_format": "myst"}, e.id
        seen.append(e.id)
    assert sorted(seen) == sorted(e.id for e in E.ERRATA) and len(seen) == len(set(seen))
    for c in cells:
        if c["cell_type"] == "markdown":
            assert "**Holds instead:**" not in "".join(c["source"])
    md = E.by_id("E4.1")._repr_markdown_()
    assert md.startswith("*claim does not hold*; Sec 4.2.\n") and "*Textual erratum" in E.by_id("E4.3").to_page_markdown()
    # no maintainer notes on the reader's page: no transcription line numbers, note ids or file paths
    for e in E.ERRATA:
        page = e.to_page_markdown()
        assert not re.search(r"\bl\. \d|lines? \d{3,}|findings_|book/findings|Provenance", page), e.id


# ------------------------------------------------------------------ evidence values
def test_chapter_3(ev):
    t = ev["E3.1"]
    bad = {r.item.split(":")[0]: r.computed for r in t if r.status == "not reproduced"}
    assert set(bad) == {"maximum_torque (engine)", "maximum_thrust (actuator)", "total_displacement (engine)"}
    # every row pinned, and each bound checked against the earlier max(half unit, 0.15 %) one:
    # reproduced needs the half SI unit (never wider than before); consistent needs the reach
    # hu(English) * f + hu(SI) (see the comment in tuken/reproduce/errata/ch3.py)
    R, P, N = "reproduced", "consistent", "not reproduced"
    want = {"bore (engine)": P, "stroke (engine)": R, "total_displacement (engine)": N,
            "maximum_torque (engine)": N, "maximum_power (engine)": R,
            "maximum_absorbed_power (dynamometer)": P, "maximum_delivered_power (dynamometer)": R,
            "maximum_thrust (actuator)": N, "maximum_linear_velocity (actuator)": R, "stroke (actuator)": R}
    assert {r.item.split(":")[0]: r.status for r in t} == want
    for r in t:
        hu_si = float(r.printed.half_unit)
        old = max(hu_si, 0.0015 * abs(r.computed))
        assert r.abs_tolerance == pytest.approx(hu_si) and r.abs_tolerance <= old
        if r.status == R:
            assert abs(r.deviation) <= hu_si
        if r.consistent_bound > 5 * old:    # the rows whose second band widened: exact conversions
            assert r.status == R and abs(r.deviation) < 1e-9, r.item
    assert bad["maximum_thrust (actuator)"] == pytest.approx(56.70, abs=0.01)
    torque = [r for r in t if r.item.startswith("maximum_torque")][0]
    assert torque.computed == pytest.approx(311.84, abs=0.01) and torque.printed == 310.5
    e = ev["E3.3"]
    assert e["Eq 3.5 delay [s]"][0] == pytest.approx(45 / 1300, abs=1e-6)   # 1200-1400 rpm band
    assert e["ratio identified / Eq 3.5 (min)"] > 8
    q = ev["E3.2"]["fuel, printed q = K_m x"]
    assert q[2] > q[0]
    f = ev["E3.4"]
    assert f["printed growth, last band / first"] == pytest.approx((1.20 / 1.34) / (0.85 / 1.23), rel=1e-12)
    assert f["Eqs 3.1-3.4 lower bound (speed ratio)"] == pytest.approx(2100 / 1300)
    assert f["printed growth, last band / first"] < 1.31 and f["simulated cell growth"] > 1.6


def test_chapter_4(ev):
    e = ev["E4.1"]
    assert e["printed change [%]"] == pytest.approx(-21.6, abs=0.1)
    assert e["PMF least squares b1 at 80 % [1e-3]"] == pytest.approx(0.110, abs=0.01)
    assert e["SRIVC b1 at 80 % [1e-3]"] == pytest.approx(0.636, abs=0.01)
    z = ev["E4.2"]
    assert z["ZOH filters (listing) b1 [1e-3]"] == pytest.approx(0.666, abs=0.001)
    assert z["ZOH filters (listing) a1"] == pytest.approx(1.9415, abs=2e-4)
    assert ev["E4.4"]["SSE ratio 4.3 / 4.2 (min)"] > 10
    g = ev["E4.5"]
    assert g["grid points"] == 30 and g["first delay [s]"] == pytest.approx(0.02) and not g["zero delay on the grid"]


def test_chapter_5(ev):
    r = ev["E5.1"]
    assert r["r^2, Eq 5.3 as printed"] > 50 and r["r^2, tuken.epa.regression"] == pytest.approx(
        r["r^2, Eq 5.3 corrected (product of sums)"], rel=1e-12)
    t = ev["E5.2"]
    vals = {r.item: r.computed for r in t}
    assert vals["torque SE limit = 13 % of Table 3.1's 230 ft-lb"] == pytest.approx(29.9)
    assert vals["power SE limit = 8 % of Table 3.1's 78 bhp"] == pytest.approx(6.24)
    p = ev["E5.3"]
    assert p["shortest period [s]"] == pytest.approx(1 / 7) and p["longest period [s]"] == pytest.approx(0.25)
    o = ev["E5.4"]
    assert o["a_o, search"] == pytest.approx(0.0, abs=1e-9) and o["a_o, desired pole"] == pytest.approx(np.exp(-0.8))
    peaks = ev["E5.5"]["peak |u| for a unit reference step"]
    assert np.ptp(peaks) < 1e-9 * max(peaks)
    s = ev["E5.9"]
    np.testing.assert_allclose(s["ratio b (listing / ZOH)"], 1.016, atol=1.5e-3)
    assert s["implied throttle gain"] == pytest.approx(5.64, abs=0.01)
    assert s["Eq 5.31 as a constant (printed num/den)"][0] == pytest.approx(0.7354, abs=1e-4)
    assert ev["E5.11"]["mean diag ratio P(Eq 5.32) / P(rud)"] != pytest.approx(1.0, abs=1e-3)


def test_chapter_6_designs(ev):
    tau = ev["E6.1"]
    for r in tau:
        if "0.30" in r.item:      # inside the rounding of the plant (Eqs 6.3-6.9 are scored jointly in ch5)
            assert r.status in ("reproduced", "consistent"), r.item
    assert sum(r.status == "not reproduced" for r in tau if "0.25" in r.item) == 12
    assert ev["E6.2"]["(1-a)^2/b1 with a = exp(-0.2/0.3)"] == pytest.approx(2.923, abs=1e-3)
    e = ev["E6.3"]
    assert e["S(1) with 461.6 for 46.16"] == pytest.approx(4.12, abs=0.01)
    d = ev["E6.4"]
    assert d.holds
    assert d["z^4 coefficient, printed R and S (46.16)"] == pytest.approx(-30.37, abs=0.02)
    assert d["z^4 coefficient with 461.6"] == pytest.approx(0.7897, abs=1e-4)
    assert d["needed for (z-a)^3 z^3"] == pytest.approx(0.7908, abs=1e-4)
    assert np.all(np.abs(d["residuals with 461.6, z^5 .. z^0"]) <= np.array(d["rounding bound of each residual"]))
    assert d["root of the printed R"] == pytest.approx(-14.41, abs=0.01)
    assert ev["E6.5"]["static gain with Eq 6.1"] == pytest.approx(1.095, abs=1e-3)


def test_chapter_6_tables(ev):
    roots = {(r.source, r.item): r for r in ev["E6.6"] if r.status != "reproduced"}
    assert len(roots) == 7
    assert roots[("Table 6.4", "case 4 pole -9.98")].computed == pytest.approx(-9.890, abs=1e-3)
    assert roots[("Table 6.2", "case 6 zero -2.41+4.25j imaginary part")].computed == pytest.approx(4.122, abs=1e-3)
    derived = {r.item: r for r in ev["E6.7"] if r.status == "not reproduced"}
    assert derived["2000-2200 rpm: omega_n"].computed == pytest.approx(2.4474, abs=1e-4)
    assert derived["1400-1600 rpm: K"].computed == pytest.approx(0.7765, abs=1e-4)
    # Table 6.10, 1600-1800 rpm: K 1.30 and omega_n 2.051 are each within the reach of Table 6.8's
    # rounding, but no single a2 gives both (K needs a2 >= 4.2108, omega_n a2 <= 4.2086): judged jointly
    joint = [r for r in ev["E6.7"] if "not reachable together" in r.reason]
    assert sorted((r.source, r.item) for r in joint) == [("Table 6.10", "1600-1800 rpm: K"),
                                                        ("Table 6.10", "1600-1800 rpm: omega_n")]
    assert sum(r.status == "not reproduced" for r in ev["E6.7"]) == 5
    assert ev["E6.7"].counts() == {"reproduced": 16, "consistent": 9, "inconclusive": 0, "not reproduced": 5,
                                  "by construction": 0}
    means = ev["E6.8"]
    assert means.counts() == {"reproduced": 3, "consistent": 0, "inconclusive": 0, "not reproduced": 21,
                             "by construction": 0}
    se = [r for r in means if r.source == "Table 6.5" and r.item == "mean torque SE vs Table B.4"][0]
    assert se.computed == pytest.approx(17.889, abs=1e-3)


def test_chapter_6_claims(ev):
    t = ev["E6.9"]
    bad = {(s, v, st): tv for s, v, st, tv, c, p, q in t.contradicted()}
    assert len(bad) == 13
    assert bad[("6.5", "speed", "SE")] == pytest.approx(256.7, rel=5e-3)
    assert bad[("6.4.1", "bhp", "SE")] == pytest.approx(1.675, abs=2e-3)
    assert "contradicted" in t.to_text()
    assert ev["E6.10"]["p (two-sided)"] == pytest.approx(0.585, abs=0.01)
    imp = [v for _, v in ev["E6.11"].values]
    np.testing.assert_allclose(sorted(imp), [16.7, 29.8, 34.6, 35.8], atol=0.2)
    pct = dict(ev["E6.12"].values)
    assert pct["gain scheduling vs one-shot: BHP m [%]"] == pytest.approx(54, abs=1)
    sw = ev["E6.13"]
    assert sw["sqrt(47.25) (printed 6.85)"] == pytest.approx(6.874, abs=1e-3)
    assert ev["E6.14"]["Tables B.1-B.2: min, max [s]"] == (0.38, 0.44)
    dz = dict(ev["E6.15"].values)
    assert dz["Table 6.2 case 5: zeta, wn"][0] == pytest.approx(0.70, abs=0.02)
    assert ev["E6.18"]["mean of Table B.4"] == pytest.approx(6.553, abs=1e-3)


def test_appendices_and_listings(ev):
    a = ev["EA.1"]
    assert a["relative error, Table 4.1 form (- T3)"] < 5e-3 < 0.1 < a["relative error, printed A.15 form (+ T3)"]
    f = dict(ev["EC.1"].values)
    w, wl = f["n = 4: phi' P phi, listing's w"]
    assert abs(w - wl) > 1e-3 * w
    w2, wl2 = f["n = 2: phi' P phi, listing's w"]
    assert wl2 == pytest.approx(w2, rel=1e-10)
    assert ev["EC.12"]["count for 1200 rpm (formula)"] == 2170
    assert ev["EC.12"]["rpm of START's count 2168"] == pytest.approx(1198.5, abs=0.01)
    assert ev["EC.5"]["max coefficient difference vs python-control"] < 1e-9


# ------------------------------------------------------------------ Appendix C map
APPENDIX_C = ROOT / "book" / "appendix_c_fortran_map.md"
SEED_ROUTINES = {
    "ONESHOT", "START", "STOP", "IDENT", "parest", "tmodel1", "tmodel2", "tmodel3", "tmodel4", "tmodel5",
    "tmodel6", "rud", "convert0", "convert1", "convert2", "convert3", "convert4", "convert5", "roots", "design",
    "control1i", "control1", "control2i", "control2ic", "control2", "control2c", "control3i", "control3ic",
    "control3", "control3c", "feedcom", "tustin24", "tustin34", "tustin44", "tustin35", "tustin45", "tustin55",
    "ENGINE", "forget"}


def _tuken_names(text):
    return sorted(set(re.findall(r"`(tuken(?:\.[A-Za-z_][A-Za-z0-9_]*)+)(?:\(\))?`", text)))


def _resolve(name):
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            obj = getattr(obj, attr)
        return obj
    raise ImportError(name)


def test_appendix_c_names_import():
    text = APPENDIX_C.read_text(encoding="utf-8")
    names = _tuken_names(text)
    assert len(names) > 40
    missing = []
    for n in names:
        try:
            _resolve(n)
        except (ImportError, AttributeError) as exc:
            missing.append(f"{n}: {exc}")
    assert not missing, missing


def test_appendix_c_covers_every_listed_routine():
    text = APPENDIX_C.read_text(encoding="utf-8")
    rows = re.findall(r"^\|\s*`([A-Za-z0-9]+)`", text, flags=re.M)
    assert SEED_ROUTINES <= set(rows), SEED_ROUTINES - set(rows)
    assert rows.count("design") == 2   # ONESHOT's and ENGINE's
