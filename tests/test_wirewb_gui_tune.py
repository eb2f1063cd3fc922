"""Plan machine bending in the real FreeCAD GUI under Xvfb, with a screenshot of the tuned wire."""
import json

import pytest

from gui_runner import gui_available, run_gui_macro
from test_wirewb_gui import assert_not_blank
from test_wirewb_document_tune import spiral_points

pytestmark = pytest.mark.skipif(not gui_available(), reason="needs freecad and xvfb-run")


def test_plan_machine_bending_in_the_gui(tmp_path):
    code, log = run_gui_macro("tune_macro.py", str(tmp_path),
                              {"WIREWB_GUI_SPIRAL": json.dumps(spiral_points())})
    assert code == 0
    assert "Traceback" not in log, log
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["ok"] and result["panel_ok"], log
    tuned = result["tuned"]
    assert tuned["collision_free"] and tuned["count"] >= 1
    assert tuned["children"] == 2 + 2 * tuned["count"]
    assert tuned["colors"] >= 2           # machine shape and target in their own colours
    assert result["undo"] == "Plan machine bending"
    assert any("make_tuned_wire(App.getDocument(" in line for line in result["recorded"]), result["recorded"]
    assert_not_blank(tmp_path / "tuned.png", least=0.005)
    assert result["playback_panel"]
    assert "hits" in result["playback_collision"] and result["playback_solids"] == 5
    # just after a bend: the pin drawn where it takes the wire furthest, in its own colour
    assert result["overshoot_pose"].startswith("bend at step ") and "the pin at its furthest" in \
        result["overshoot_status"], result
    assert result["overshoot_solids"] == 5 and result["overshoot_colors"] >= 2
    assert_not_blank(tmp_path / "playback_overshoot.png", least=0.01)
    assert result["panel_closed"] and result["after_close_step"] == 0
    assert_not_blank(tmp_path / "playback.png", least=0.01)   # line drawing, body see-through (1.0: 1.9 %)
