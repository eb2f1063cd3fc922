"""The README's demo: every pipeline end to end on the built-in example."""
import json
import os
import subprocess

from conftest import ROOT


def test_demo_runs_every_stage(tmp_path, freecad):
    proc = subprocess.run([os.path.join(ROOT, "wirewb"), "demo", "--out", str(tmp_path)],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=300)
    log = proc.stdout.decode()
    assert proc.returncode == 0, log
    summary = json.loads((tmp_path / "demo-summary.json").read_text())
    assert summary["slice"]["contours"] == 4 and summary["slice"]["crossings"] == 10
    assert summary["planar"]["stable"] and len(summary["planar"]["assembly_order"]) == 4
    assert [w["step"] for w in summary["planar_wires"]] == [1, 2, 3, 4]
    assert all(os.path.exists(path) for w in summary["planar_wires"] for path in w["files"].values())
    assert summary["fit"]["max_error_mm"] <= 0.6
    assert summary["tune"]["collision_free"] and summary["tune"]["tuned"] >= summary["tune"]["optimal"]
    assert len(summary["machine"]["files"]) == 6 and summary["machine"]["refused"] == {}
    assert "results in" in log and "Traceback" not in log
