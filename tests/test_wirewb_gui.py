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
    assert_not_blank(tmp_path / "slicing.png")
    # Solve layering and assembly through its task panel
    assert result["layering_panel_ok"] and result["assembly"]["stable"]
    assert len(result["assembly"]["steps"]) == 4 and result["assembly"]["steps"][0].startswith("Step 1: ")
    assert len(result["tops"]) == 10 and sum(t is not None for t in result["tops"]) >= 6
    assert result["undo_after_layering"] == "Solve layering and assembly"
    # the panels' work is recorded as a line a macro replays: undone and replayed, the same order
    assert result["recorded_layering"] and "App.getDocument('GuiSlicing').getObject('Structure')" \
        in result["recorded_layering"][-1], result["recorded_layering"]
    assert result["replayed_order_same"]
    recorded = "\n".join(result["recorded"])
    for call in ("add_slice_plane(", "extract_contours(", "solve_layering_in_document(",
                 "make_wires_in_document(", "make_fitted_wire(", "export_objects("):
        assert call in recorded, (call, result["recorded"])
    assert_not_blank(tmp_path / "layering.png")
    # Make wires through its task panel: target and rest shape per wire, constraints marked, undo
    assert result["wires_panel_ok"] and result["wires"]["kinds"] == ["Rest"] * 4 + ["Target"] * 4
    assert result["wires"]["marks"] > 0 and result["wires"]["report"][0].startswith("the wires")
    # ... and, as `wirewb planar` does, each wire played on the machine: its verdict in the report
    assert sum(" on diwire: " in line for line in result["wires"]["report"]) == 4, result["wires"]["report"]
    # Stop while the wires are played on the machine: the document as it was, the reason said
    assert result["machine_bending_status"].startswith("machine bending of wire ")
    assert result["wires_stopped_unchanged"]
    assert any("machine-bending check was stopped" in text for text in result["wires_stopped_dialogs"])
    assert result["wires"]["red_points"] == result["wires"]["marks"]     # active constraints in red
    assert result["undo_after_wires"] == "Make wires" and result["wires_after_undo"]
    assert_not_blank(tmp_path / "wires.png", least=0.005)
    # a contour left out (Included = false) is drawn dimmed and thin, and back when included
    width, dimmed_width, colour = result["dimmed"]
    assert dimmed_width < width == result["undimmed_width"] and min(colour) > 0.75
    assert_not_blank(tmp_path / "dimmed.png")
    # Fit for bending through its task panel (OK pressed): a contour and a drawn wire
    assert result["fit_panel_ok"]
    (contour_label, *contour_counts), (stadium_label, *stadium_counts) = result["fitted"]
    assert contour_label == "Fitted Contour 1" and contour_counts[0] >= 4 and contour_counts[3] <= 0.6
    # line, arc, line: exact, but for the chords its arc was discretized into (within DEFLECTION_MM)
    from WireWorkbench.cad.wires import DEFLECTION_MM
    assert stadium_counts[:3] == [3, 2, 1] and stadium_counts[3] <= 1.25 * DEFLECTION_MM
    assert result["fit_colors"] == [2, 2]    # lines and arcs drawn in their own colours
    assert_not_blank(tmp_path / "fitting.png", least=0.01)
    assert result["export_panel_ok"] and result["exported"] == ["Fitted_Stadium.gcode"]
    assert "G21" in (tmp_path / "Fitted_Stadium.gcode").read_text()
    # Send to machine: a Grbl emulator on a pseudo-terminal; the operator is asked at the cut
    assert result["send_started"]
    assert result["send_status"] and "acknowledged" in result["send_status"][0], result["send_status"]
    assert result["send_progress"] == [4]          # every step of line, arc, line, cut
    assert any("cut the wire and reload" in d for d in result["dialog"])
    assert result["emulator_received"] >= 10      # line, the arc held at one pin angle, line, cut
    # a fault with the last feed made but unanswered: the panel asks, and starts after it
    assert result["fault_status"] and "was sent but never answered" in result["fault_status"][0]
    assert any("Which is the last step it made?" in d for d in result["dialog"])
    assert result["fault_spins"] == [3], result["fault_spins"]


def assert_not_blank(path, least=0.05):
    image = read_png(str(path))
    drawn = (image[..., :3].min(axis=2) < 0.9).mean()
    assert least < drawn < 0.9, "the 3D view screenshot %s looks empty" % path.name


def test_a_fit_stopped_in_the_gui_leaves_the_document_unchanged(tmp_path):
    code, log = run_gui_macro("fit_stop_macro.py", str(tmp_path), {})
    assert code == 0
    assert "Traceback" not in log, log
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["ok"] and result.get("stop_clicked"), result
    assert 0 < result["progress_seen"][-1] < 1000       # the bar had moved when Stop was pressed
    assert result["unchanged"] and result["panel_still_open"]
    assert "stopped; nothing was changed" in log
    assert result["pieces"] == [["Fitted Hook piece 1", 0, 1, True], ["Fitted Hook piece 2", 1, 1, True]]
    # the compiled fitter loads in a thread (2 s the first time on a machine): the GUI goes on
    assert result["waited_for"] == "slept" and result["ticks_while_waiting"] >= 10
    assert result["raised_in_gui_thread"]
    assert result["bar_while_loading"] == "loading"   # and the window painted it (fit-loading.png)
