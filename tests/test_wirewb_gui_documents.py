"""Documents in the real FreeCAD GUI under Xvfb: a design written headless looks like one made
with the commands, and a layering that fails on a real mesh says why in a dialog that fits."""
import json
import os
import re
import subprocess

import pytest

from conftest import ROOT, shared_path
from gui_runner import gui_available, run_gui_macro
from test_wirewb_gui import assert_not_blank

pytestmark = pytest.mark.skipif(not gui_available(), reason="needs freecad and xvfb-run")

PLANES = ["z=40", "x=0", "y=0", "origin=25,0,40 normal=1,0,0.4"]
# the cow is 1.3 mm long: ten planes cut it into 21 small contours that steel wire cannot hold
COW_PLANES = ["z=0", "y=0", "x=0", "x=0.3", "x=-0.3", "z=-0.1", "z=-0.12", "y=0.1", "y=-0.1", "x=0.15"]


def test_designs_and_a_failed_solve_in_the_gui(tmp_path):
    cow = shared_path("meshes", "cow.off")
    blob = os.path.join(ROOT, "examples", "blob.obj")
    arguments = [os.path.join(ROOT, "wirewb"), "planar", blob, "--machine", "none", "--out", str(tmp_path / "cli")]
    for plane in PLANES:
        arguments += ["--plane", plane]
    subprocess.run(arguments, check=True, stdout=subprocess.DEVNULL, timeout=300)
    code, log = run_gui_macro("documents_macro.py", str(tmp_path), {
        "WIREWB_GUI_DESIGN": str(tmp_path / "cli" / "design.FCStd"), "WIREWB_GUI_MESH": blob,
        "WIREWB_GUI_PLANES": ";".join(PLANES), "WIREWB_GUI_FAIL_MESH": cow,
        "WIREWB_GUI_FAIL_PLANES": ";".join(COW_PLANES)})
    assert code == 0
    assert "Traceback" not in log, log   # FreeCAD swallows exceptions raised in commands
    assert "blocked import" not in log and "Active task dialog" not in log
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["ok"], log
    check_headless_design(result, tmp_path)
    check_failed_solve(result)
    before, after = result["coincide_undo"]              # a refused Extract contours
    assert after == before and result["coincide_transaction"] is None
    assert result["coincide_undo_after_edit"] == ["Resize"] + before
    assert "coincide" in result["dialogs"][2]["text"]


def check_headless_design(result, tmp_path):
    headless, made = result["headless"], result["gui"]
    kinds = {"SlicePlane": "ViewProviderSlicePlane", "Contour": "ViewProviderContour",
             "Structure": "ViewProviderStructure", "Crossing": "ViewProviderCrossing",
             "Assembly": "ViewProviderAssembly", "AssemblyStep": "ViewProviderAssemblyStep"}
    for name, look in headless.items():
        kind = name.rstrip("0123456789")
        if kind in kinds:
            assert look["provider"] == kinds[kind], (name, look)
            assert result["headless_proxies"][name] == kind    # the features restored too
    assert headless["Shape"]["visible"]                          # the mesh, under its wires
    assert not headless["SlicePlane"]["visible"] and headless["SlicePlane"]["Transparency"] == 75
    assert not headless["Contour"]["visible"] and headless["Contour"]["LineColor"] != [0, 0, 0]
    assert headless["Crossing"]["PointColor"] != [0.9, 0.1, 0.1]  # coloured by the wire on top
    assert len({tuple(headless[n]["LineColor"]) for n in headless if n.startswith("AssemblyStep")}) == 4
    assert headless["AssemblyStep"]["icon"] == "WireWB_SolveLayering.svg"
    assert len(result["step_offsets"]) == 4 and max(result["step_offsets"]) == 0.0   # no saw teeth
    assert headless == made                                      # the same whichever way it was made
    assert result["gui_reopened"] == made
    assert_not_blank(tmp_path / "headless_design.png")


def check_failed_solve(result):
    assert result["fail_contours"] >= 15
    failure, refused = result["dialogs"][:2]
    assert failure["fits"] and failure["ok_on_screen"], failure
    lines = [failure["text"]] + failure["informative"].split("\n\n")
    assert lines[0] == "no stable order found" and len(lines) <= 6, lines
    assert "scale the shape up" in lines[1]                     # the real cause, as the CLI says
    assert re.match(r"largest stable partial sequence \(\d+ of %d wires\)" % result["fail_contours"], lines[2])
    assert sum("cannot be held" in line for line in lines) == 1  # near-copies grouped
    assert "a pair needs two crossings" not in failure["informative"]
    details = failure["details"].splitlines()
    assert len(details) > 20 and sum("cannot be held" in line for line in details) >= 5
    assert not result["panel_open_after_failure"]
    assert result["undo_unchanged"] and result["objects_unchanged"]
    assert result["active_transaction"] is None
    assert result["panel_reopened"] and "task panel is open" in refused["text"]
    assert result["cancelled"] and not result["panel_open_at_end"]
    assert result["undo_after_edit"][0] == "Resize" and result["undo_after_edit"][1] != "Resize"
