# Runs inside the FreeCAD GUI (xvfb-run freecad this.py): fits a drawn spiral, runs
# "Plan machine bending" through its task panel and saves screenshots of the 3D view.
import json
import os
import sys

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))   # macro_support beside this file
import macro_support  # noqa: E402
from macro_support import OUT, click_task_button  # noqa: E402



def scenario(result):
    import Part
    Gui.activateWorkbench("WireWorkbench")
    doc = App.newDocument("GuiTune")
    points = json.loads(os.environ["WIREWB_GUI_SPIRAL"])
    spiral = doc.addObject("Part::Feature", "Spiral")
    spiral.Shape = Part.makePolygon([App.Vector(*p) for p in points])
    doc.recompute()
    from WireWorkbench.features.fitted_wire import make_fitted_wire
    fitted = make_fitted_wire(spiral, machine="tuneit-desktop", material="aluminium-1.5mm")
    doc.recompute()
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(fitted)
    Gui.runCommand("WireWB_PlanMachineBending")
    QtGui.QApplication.processEvents()
    result["panel_ok"] = click_task_button("AcceptRole")
    for _ in range(20):
        QtGui.QApplication.processEvents()
    tuned = doc.getObject("TunedWire")
    result["tuned"] = None if tuned is None else {
        "count": tuned.TunedCount, "collision_free": tuned.CollisionFree,
        "points": list(tuned.TunedPoints), "children": len(tuned.Shape.childShapes()),
        "colors": len(set(tuned.ViewObject.LineColorArray))}
    result["undo"] = doc.UndoNames[0] if doc.UndoNames else None
    for obj in doc.Objects:
        obj.ViewObject.Visibility = obj is tuned
    view = Gui.activeDocument().activeView()
    view.viewTop()
    view.fitAll()
    view.saveImage(os.path.join(OUT, "tuned.png"), 1000, 750, "White")
    # playback of the design as drawn, through the Play machine bending panel
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(tuned)
    Gui.runCommand("WireWB_PlayMachineBending")
    QtGui.QApplication.processEvents()
    combos = [c for c in Gui.getMainWindow().findChildren(QtGui.QComboBox)
              if c.findText("design") >= 0 and c.findText("machine") >= 0]
    sliders = Gui.getMainWindow().findChildren(QtGui.QSlider)
    result["playback_panel"] = bool(combos and sliders)
    combos[-1].setCurrentIndex(combos[-1].findText("design"))
    sliders[-1].setValue(sliders[-1].maximum())
    Gui.Selection.clearSelection()   # the selection highlight would hide the colours
    for _ in range(10):
        QtGui.QApplication.processEvents()
    result["playback_collision"] = tuned.PlaybackCollision
    result["playback_solids"] = len(tuned.Shape.Solids)
    view.viewTop()
    view.fitAll()
    view.saveImage(os.path.join(OUT, "playback.png"), 1000, 750, "White")
    # just after the first bend of the machine's program: the pin at its furthest position
    combos[-1].setCurrentIndex(combos[-1].findText("machine"))
    steps = json.loads(tuned.BendProgram)["steps"]
    first_bend = next(k for k, st in enumerate(steps) if st["op"] == "bend" and k > 0)
    sliders[-1].setValue(first_bend + 1)
    for _ in range(10):
        QtGui.QApplication.processEvents()
    labels = [l.text() for l in Gui.getMainWindow().findChildren(QtGui.QLabel) if "step %d of" % (first_bend + 1)
              in l.text()]
    result["overshoot_pose"] = tuned.PlaybackPose
    result["overshoot_status"] = labels[-1] if labels else ""
    result["overshoot_solids"] = len(tuned.Shape.Solids)
    result["overshoot_colors"] = len(set(tuple(c) for c in tuned.ViewObject.DiffuseColor))
    view.viewTop()
    view.fitAll()
    view.saveImage(os.path.join(OUT, "playback_overshoot.png"), 1000, 750, "White")
    result["panel_closed"] = click_task_button("RejectRole")
    QtGui.QApplication.processEvents()
    result["after_close_step"] = tuned.PlaybackStep
    result["recorded"] = [l for l in macro_support.console_commands() if "WireWorkbench." in l]


macro_support.echo_commands_to_console()
macro_support.start(scenario)
