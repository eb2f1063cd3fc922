# Runs inside the FreeCAD GUI (xvfb-run freecad this.py): drives the slicing commands
# as a user would and saves a screenshot of the 3D view.  Arguments come by environment.
import json
import os
import traceback

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

OUT = os.environ["WIREWB_GUI_OUT"]
MESH = os.environ["WIREWB_GUI_MESH"]


DIALOGS = []


def close_dialog():
    dialog = QtGui.QApplication.activeModalWidget()
    if dialog is not None:
        DIALOGS.append(dialog.text() if hasattr(dialog, "text") else dialog.windowTitle())
        dialog.close()


def click_task_button(name):
    """Press OK or Cancel of the open task panel, as a user would."""
    for box in Gui.getMainWindow().findChildren(QtGui.QDialogButtonBox):
        for button in box.buttons():
            if box.buttonRole(button) == getattr(QtGui.QDialogButtonBox, name) and button.isVisible():
                button.click()
                return True
    return False


def layering_scenario(doc, result):
    """Solve layering and assembly through its task panel; wires coloured by step."""
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(doc.getObject("Structure"))
    Gui.runCommand("WireWB_SolveLayering")
    QtGui.QApplication.processEvents()
    result["layering_panel_ok"] = click_task_button("AcceptRole")
    QtGui.QApplication.processEvents()
    assembly = doc.getObject("Assembly")
    result["assembly"] = {"stable": assembly.Stable, "order": list(assembly.Order),
                          "steps": [s.Label for s in assembly.Group]} if assembly else None
    result["tops"] = [c.Top.Label if c.Top else None for c in doc.getObject("Structure").Group]
    result["undo_after_layering"] = doc.UndoNames[0]
    view = Gui.activeDocument().activeView()
    view.viewIsometric()
    view.fitAll()
    view.saveImage(os.path.join(OUT, "layering.png"), 1000, 750, "White")


def dimmed_scenario(doc, result):
    """A contour set to Included = false is drawn dimmed and thin; back to normal after."""
    contours = [o for o in doc.Objects if o.Name.startswith("Contour")]
    for obj in doc.Objects:
        obj.ViewObject.Visibility = obj in contours or obj.isDerivedFrom("Mesh::Feature")
    left_out = contours[1]
    width = left_out.ViewObject.LineWidth
    left_out.Included = False
    doc.recompute()
    QtGui.QApplication.processEvents()
    result["dimmed"] = [width, left_out.ViewObject.LineWidth, list(left_out.ViewObject.LineColor)[:3]]
    view = Gui.activeDocument().activeView()
    view.viewIsometric()
    view.fitAll()
    view.saveImage(os.path.join(OUT, "dimmed.png"), 1000, 750, "White")
    left_out.Included = True
    doc.recompute()
    result["undimmed_width"] = left_out.ViewObject.LineWidth


def fit_scenario(doc, result):
    """Fit for bending on a contour and a drawn wire, through the task panel."""
    import Part
    V = App.Vector
    stadium = doc.addObject("Part::Feature", "Stadium")
    stadium.Shape = Part.Wire([Part.LineSegment(V(-60, -80, 0), V(40, -80, 0)).toShape(),
                               Part.Arc(V(40, -80, 0), V(70, -50, 0), V(40, -20, 0)).toShape(),
                               Part.LineSegment(V(40, -20, 0), V(-60, -20, 0)).toShape()])
    doc.recompute()
    contour = doc.getObject("Contour")
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(contour)
    Gui.Selection.addSelection(stadium)
    Gui.runCommand("WireWB_FitForBending")
    QtGui.QApplication.processEvents()
    result["fit_panel_ok"] = click_task_button("AcceptRole")
    QtGui.QApplication.processEvents()
    fitted = [o for o in doc.Objects if o.Name.startswith("FittedWire")]
    result["fitted"] = [(o.Label, o.Segments, o.Lines, o.Arcs, float(o.MaxError)) for o in fitted]
    for obj in doc.Objects:
        obj.ViewObject.Visibility = obj in fitted or obj.Name == "Stadium"
    stadium.ViewObject.LineColor = (0.7, 0.7, 0.7)
    Gui.Selection.clearSelection()
    QtGui.QApplication.processEvents()
    result["fit_colors"] = [len(set(o.ViewObject.LineColorArray)) for o in fitted]
    view = Gui.activeDocument().activeView()
    view.viewTop()
    view.fitAll()
    view.saveImage(os.path.join(OUT, "fitting.png"), 1000, 750, "White")
    export_scenario(fitted, result)


def export_scenario(fitted, result):
    """Export machine program: the panel proposes a file in the last folder; OK writes it."""
    params = App.ParamGet("User parameter:BaseApp/Preferences/Mod/WireWorkbench/Export")
    params.SetString("Folder", OUT)
    params.SetString("Format", "grbl")
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(fitted[1])
    Gui.runCommand("WireWB_ExportMachineProgram")
    QtGui.QApplication.processEvents()
    result["export_panel_ok"] = click_task_button("AcceptRole")
    result["exported"] = sorted(f for f in os.listdir(OUT) if f.endswith(".gcode"))
    send_scenario(fitted[1], result)


def answer_yes():
    """Answer the operator's question (cut and reload the wire?) as a user at the bench would."""
    box = QtGui.QApplication.activeModalWidget()
    if isinstance(box, QtGui.QMessageBox):
        DIALOGS.append(box.text())
        box.button(QtGui.QMessageBox.Yes).click()


def send_scenario(fitted, result):
    """Send to machine: a Grbl emulator on a real pseudo-terminal, progress in the panel."""
    import sys
    import time
    sys.path.append(os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
    from grbl_emulator import GrblEmulator
    fitted.Machine = "grbl-bender"
    fitted.Document.recompute()
    with GrblEmulator() as emulator:
        params = App.ParamGet("User parameter:BaseApp/Preferences/Mod/WireWorkbench/Send")
        params.SetString("Port", emulator.port)
        params.SetBool("DryRun", False)
        Gui.Selection.clearSelection()
        Gui.Selection.addSelection(fitted)
        Gui.runCommand("WireWB_SendToMachine")
        QtGui.QApplication.processEvents()
        yes = QtCore.QTimer()
        yes.timeout.connect(answer_yes)
        yes.start(200)
        result["send_started"] = click_task_button("AcceptRole")
        deadline = time.monotonic() + 60
        bars = []
        while time.monotonic() < deadline:
            QtGui.QApplication.processEvents()
            bars = [b.value() for b in Gui.getMainWindow().findChildren(QtGui.QProgressBar)
                    if b.isVisible() and b.maximum() > 1]
            labels = [l.text() for l in Gui.getMainWindow().findChildren(QtGui.QLabel) if l.isVisible()]
            done = [t for t in labels if "acknowledged" in t or "stopped" in t or "error" in t.lower()]
            if done:
                break
            time.sleep(0.02)
        yes.stop()
        result["send_status"] = done
        result["send_progress"] = bars
        result["emulator_received"] = len(emulator.received)
        Gui.getMainWindow().grab().save(os.path.join(OUT, "send_panel.png"))
        click_task_button("RejectRole")


def run():
    result = {"ok": False}
    try:
        import Mesh
        Gui.activateWorkbench("WireWorkbench")
        result["workbench"] = Gui.activeWorkbench().name()
        doc = App.newDocument("GuiSlicing")
        mesh = doc.addObject("Mesh::Feature", "Shape")
        mesh.Mesh = Mesh.Mesh(MESH)
        doc.recompute()
        from WireWorkbench.cad.convert import plane_placement
        from WireWorkbench.geometry.planes import parse_plane
        planes = []
        for text in os.environ["WIREWB_GUI_PLANES"].split(";"):
            Gui.Selection.clearSelection()
            Gui.Selection.addSelection(mesh)
            Gui.runCommand("WireWB_AddSlicePlane")
            plane = Gui.Selection.getSelection()[0]
            plane.Placement = plane_placement(parse_plane(text))
            planes.append(plane)
        doc.recompute()
        Gui.Selection.clearSelection()
        for plane in planes:
            Gui.Selection.addSelection(plane)
        Gui.runCommand("WireWB_ExtractContours")
        structure = doc.getObject("Structure")
        result["contours"] = len([o for o in doc.Objects if o.Name.startswith("Contour")])
        result["crossings"] = structure.CrossingCount if structure else 0
        result["undo_names"] = doc.UndoNames
        mesh.ViewObject.Transparency = 60
        view = Gui.activeDocument().activeView()
        view.viewIsometric()
        view.fitAll()
        view.saveImage(os.path.join(OUT, "slicing.png"), 1000, 750, "White")
        doc.undo()
        result["after_undo"] = len(doc.Objects)
        # a command that fails shows a dialog (closed here as a user would) and changes nothing
        objects_before = len(doc.Objects)
        Gui.Selection.clearSelection()
        QtCore.QTimer.singleShot(500, close_dialog)
        Gui.runCommand("WireWB_ExtractContours")
        QtGui.QApplication.processEvents()
        result["dialog"] = DIALOGS
        result["after_failed_command"] = len(doc.Objects) - objects_before
        doc.redo()   # the contours again
        layering_scenario(doc, result)
        dimmed_scenario(doc, result)
        fit_scenario(doc, result)
        result["ok"] = True
    except Exception:
        traceback.print_exc()
    finally:
        with open(os.path.join(OUT, "result.json"), "w") as handle:
            json.dump(result, handle)
        QtGui.QApplication.quit()


QtCore.QTimer.singleShot(1000, run)
