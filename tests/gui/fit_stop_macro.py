# Runs inside the FreeCAD GUI (xvfb-run freecad this.py): "Fit for bending" on a dense
# drawing, Stop pressed while it fits (the progress bar moving), then a drawing with a
# cusp fitted through to one wire per piece.  Results go to WIREWB_GUI_OUT/result.json.
import json
import math
import os
import sys

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))   # macro_support beside this file
import macro_support  # noqa: E402
from macro_support import OUT, task_button  # noqa: E402

result = {"ok": False, "progress_seen": []}


def press_stop():
    """As a user would: watch the bar move, then click Stop."""
    bars = [b for b in Gui.getMainWindow().findChildren(QtGui.QProgressBar) if b.maximum() == 1000]
    stops = [b for b in Gui.getMainWindow().findChildren(QtGui.QPushButton) if b.text() == "Stop"]
    result["progress_seen"].append(bars[0].value() if bars else None)
    Gui.getMainWindow().grab().save(os.path.join(OUT, "fit-progress.png"))
    if stops and stops[0].isEnabled() and (result["progress_seen"][-1] or len(result["progress_seen"]) > 50):
        stops[0].click()
        result["stop_clicked"] = True
    else:
        QtCore.QTimer.singleShot(100, press_stop)


def slow_first_load():
    """The compiled fitter's load as on a new machine (about 2 s there, 0.6 s here), once."""
    import time
    from WireWorkbench.tuneit import compiled_candidates
    real = compiled_candidates.available

    def slow():
        compiled_candidates.available = real
        time.sleep(0.6)
        return real()
    compiled_candidates.available = slow


def look_while_loading():
    """What the user sees while the fitter loads: the bar says so, the window paints."""
    bars = [b for b in Gui.getMainWindow().findChildren(QtGui.QProgressBar) if b.maximum() == 1000]
    result["bar_while_loading"] = bars[0].text() if bars else None
    Gui.getMainWindow().grab().save(os.path.join(OUT, "fit-loading.png"))


def waits_painting(result):
    """widgets.in_background, which loads the compiled fitter: the GUI thread keeps taking
    events while the work runs, and the work's exception reaches it."""
    import time
    from WireWorkbench.gui.widgets import in_background
    ticks = []
    timer = QtCore.QTimer()
    timer.timeout.connect(lambda: ticks.append(1))
    timer.start(20)
    result["waited_for"] = in_background(lambda: time.sleep(0.5) or "slept")
    timer.stop()
    result["ticks_while_waiting"] = len(ticks)
    try:
        in_background(lambda: 1 / 0)
    except ZeroDivisionError:
        result["raised_in_gui_thread"] = True


def scenario(result):
    import Part
    Gui.activateWorkbench("WireWorkbench")
    waits_painting(result)
    doc = App.newDocument("FitStop")
    V = App.Vector
    spiral = [V((40 + 10 * t) * math.cos(t), (40 + 10 * t) * math.sin(t), 0)
              for t in [k * 0.01 for k in range(1500)]]    # 1,500 points under 1 mm apart
    dense = doc.addObject("Part::Feature", "Spiral")
    dense.Shape = Part.makePolygon(spiral)
    doc.recompute()
    before = [o.Name for o in doc.Objects]
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(dense)
    Gui.runCommand("WireWB_FitForBending")
    QtGui.QApplication.processEvents()
    slow_first_load()
    QtCore.QTimer.singleShot(200, look_while_loading)
    QtCore.QTimer.singleShot(300, press_stop)
    task_button("AcceptRole").click()        # fits until Stop, then returns to the panel
    QtGui.QApplication.processEvents()
    result["after_stop"] = [o.Name for o in doc.Objects]
    result["unchanged"] = result["after_stop"] == before
    result["panel_still_open"] = task_button("AcceptRole") is not None
    task_button("RejectRole").click()
    QtGui.QApplication.processEvents()
    # a hook with a cusp: split into two fitted wires, one program each
    hook = doc.addObject("Part::Feature", "Hook")
    hook.Shape = Part.makePolygon([V(0, 0, 0), V(60, 0, 0), V(0, 1, 0)])
    doc.recompute()
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(hook)
    Gui.runCommand("WireWB_FitForBending")
    QtGui.QApplication.processEvents()
    task_button("AcceptRole").click()
    QtGui.QApplication.processEvents()
    fitted = [o for o in doc.Objects if o.Name.startswith("FittedWire")]
    result["pieces"] = [(o.Label, o.Piece, o.Segments, bool(o.BendProgram)) for o in fitted]


macro_support.start(scenario, result)
