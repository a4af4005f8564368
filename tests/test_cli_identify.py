"""``python -m tuken identify`` (the lead wires it into tuken/__main__.py)."""
import argparse
import io
import json
from contextlib import redirect_stdout

import pytest

from tuken.cli import identify


def _run(argv):
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers()
    identify.add_parser(sub)
    args = parser.parse_args(["identify", *argv])
    buf = io.StringIO()
    with redirect_stdout(buf):
        rc = args.func(args)
    return rc, buf.getvalue()


def test_identify_json_has_both_paths_and_six_candidates():
    rc, out = _run(["--json", "--seed", "1"])
    assert rc == 0
    doc = json.loads(out)
    for path in ("throttle", "speed"):
        cands = doc[path]["candidates"]
        assert [c["model"] for c in cands] == [1, 2, 3, 4, 5, 6]
        sel = doc[path]["selected"]
        assert sel["sse"] == min(c["sse"] for c in cands if c["sse"] is not None)
        c2 = cands[1]
        assert set(c2) == {"model", "delay_s", "num", "den", "sse", "damping", "natural_frequency"}
        assert c2["den"][0] == 1.0 and 0 <= c2["delay_s"] <= 0.6 and c2["damping"] > 0


def test_identify_tables_layout():
    rc, out = _run(["--prefilter", "6.5"])
    assert rc == 0
    assert "Tables 6.1/6.2" in out and "Tables 6.3/6.4" in out and "prefilter 6.5" in out
    assert out.count("selected (minimum SSE)") == 2


def test_identify_rejects_bad_prefilter():
    with pytest.raises(ValueError):
        _run(["--prefilter", "-1"])


def test_identify_offers_methods_and_criteria():
    rc, out = _run(["--json", "--seed", "1", "--criterion", "bic"])
    assert rc == 0
    doc = json.loads(out)
    assert doc["criterion"] == "bic"
    with pytest.raises(SystemExit):
        _run(["--criterion", "largest"])
    with pytest.raises(SystemExit):
        _run(["--method", "arx"])
