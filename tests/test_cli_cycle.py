"""python -m tuken cycle: the README's main job for the foundation."""
import json
import subprocess
import sys


def run(*args):
    return subprocess.run([sys.executable, "-m", "tuken", *args], capture_output=True, text=True, timeout=120)


def test_cycle_summary_text():
    r = run("cycle")
    assert r.returncode == 0, r.stderr
    assert "1199 (one per second, 1199 s)" in r.stdout
    assert "motoring records  178" in r.stdout
    assert "reference work    5.461 bhp-hr" in r.stdout


def test_cycle_json_and_plot(tmp_path):
    png = tmp_path / "fig51.png"
    r = run("cycle", "--json", "--plot", str(png))
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["records"] == 1199 and data["motoring_records"] == 178
    assert abs(data["reference_work_bhp_hr"] - 5.4608) < 1e-3
    assert png.stat().st_size > 10_000


def test_cycle_bad_file_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,speed_pct,torque_pct,motoring\n1,x,0,0\n")
    r = run("cycle", "--schedule", str(bad))
    assert r.returncode == 1
    assert "line 2: speed_pct is not a number" in r.stderr
    assert "Traceback" not in r.stderr
