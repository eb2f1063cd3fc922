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
    # the 100 mm example is too small for 15 mm feeds: its wires are made and said not to hold
    assert not summary["planar"]["wires_hold"] and len(summary["planar"]["wires"]) == 4
    assert summary["holding"]["stable"] and summary["holding"]["gravity_factor"] > 1
    # the holding sphere's cap wire runs into itself at rest from its default cut (its ends pass
    # each other): the cut moves along the same stretch, and every wire is made
    refused = {(source, w["id"]) for source in ("planar", "holding") for w in summary[source]["wires"]
               if w["refused"]}
    assert refused == set() and "REPAIRED: contour 4: its rest shape ran into itself" in log
    made = {(source, k) for source in ("planar", "holding") for k in (1, 2, 3, 4)} - refused
    assert {(w["source"], w["contour"]) for w in summary["planar_wires"]} == made
    holding = [w for w in summary["planar_wires"] if w["source"] == "holding"]
    # every format but the How To Mechatronics sketch, whose uninitialised 'int sign' makes any
    # bend but 1-9 deg and whole tens unsafe: refused with the firmware line
    assert all(len(w["files"]) == 5 and set(w["refused"]) == {"htm"} for w in holding)
    # the example's kinked wires may need a bend past a smaller machine's limit: refused, saying so
    assert all("beyond its largest bend" in reason or "'int sign' never set" in reason
               for w in summary["planar_wires"] for reason in w["refused"].values())
    assert all(os.path.exists(path) for w in summary["planar_wires"] for path in w["files"].values())
    assert summary["fit"]["max_error_mm"] <= 0.6
    assert summary["tune"]["collision_free"] and summary["tune"]["tuned"] >= summary["tune"]["optimal"]
    # every planar wire's rest program checked on the 2D bender, in the reports and the output
    verdicts = json.loads(open(summary["tune"]["planar_wires"]).read())["wires"]
    assert sorted(row["wire"] for row in verdicts) == sorted("%s contour %d" % wire for wire in made)
    assert all(row["as_designed"] or row["collision_free"] or row["untunable"] for row in verdicts)
    assert log.count(" on diwire: ") >= len(made)
    # the hook's arc: the stock HTM sketch cannot strike it (see test_wirewb_arc_springback)
    assert len(summary["machine"]["files"]) == 5 and set(summary["machine"]["refused"]) == {"htm"}
    # the fitted heart on its machine: pin and springback kept, so only that sketch and the
    # original DIWire's 300-byte memory (301 needed) refuse it
    fit_made = summary["machine"]["fit"]
    assert len(fit_made["files"]) == 4 and set(fit_made["refused"]) == {"htm", "diwire-binary"}
    assert "sign" in fit_made["refused"]["htm"] and "at most 300" in fit_made["refused"]["diwire-binary"]
    booklet = summary["instructions"]
    assert os.path.getsize(booklet["assembly_pdf"]) > 10000 and booklet["pages"] >= 1 + 4 + 4
    assert "results in" in log and "Traceback" not in log
