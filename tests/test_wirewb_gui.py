"""The workbench in the real FreeCAD GUI under Xvfb, driven as a user would."""
import json
import os

import pytest

from conftest import ROOT
from gui_runner import gui_available, run_gui_macro

pytestmark = pytest.mark.skipif(not gui_available(), reason="needs freecad and xvfb-run")


def read_png(path):
    import matplotlib.image
    return matplotlib.image.imread(path)


def test_slicing_commands_in_the_gui(tmp_path):
    code, log = run_gui_macro("slicing_macro.py", str(tmp_path), {
        "WIREWB_GUI_MESH": os.path.join(ROOT, "examples", "blob.obj"),
        "WIREWB_GUI_PLANES": "z=40;x=0;y=0;origin=25,0,40 normal=1,0,0.4"})
    assert code == 0
    assert "Traceback" not in log, log   # FreeCAD swallows exceptions raised in commands
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["ok"] and result["workbench"] == "WireWorkbench"
    assert result["contours"] == 4 and result["crossings"] == 10
    assert result["undo_names"][0] == "Extract contours"
    assert result["after_undo"] == 5          # the mesh and its four planes
    assert result["after_failed_command"] == 0 and result["dialog"]
    assert "select slice planes" in log       # the error also reaches the report view
    image = read_png(str(tmp_path / "slicing.png"))
    drawn = (image[..., :3].min(axis=2) < 0.9).mean()
    assert 0.05 < drawn < 0.9, "the 3D view screenshot looks empty"
