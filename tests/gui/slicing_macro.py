# Runs inside the FreeCAD GUI (xvfb-run freecad this.py): drives the slicing commands
# as a user would and saves a screenshot of the 3D view.  Arguments come by environment.
import os
import sys

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))   # macro_support beside this file
import macro_support  # noqa: E402
from macro_support import OUT, add_planes, click_task_button, task_button  # noqa: E402

MESH = os.environ["WIREWB_GUI_MESH"]


DIALOGS = []


def close_dialog():
    dialog = QtGui.QApplication.activeModalWidget()
    if dialog is not None:
        DIALOGS.append(dialog.text() if hasattr(dialog, "text") else dialog.windowTitle())
        dialog.close()


def run_on_structure(doc, command):
    """Select the Structure, run a command with a task panel and press its OK; True if pressed."""
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(doc.getObject("Structure"))
    Gui.runCommand(command)
    QtGui.QApplication.processEvents()
    pressed = click_task_button("AcceptRole")
    QtGui.QApplication.processEvents()
    return pressed


def layering_scenario(doc, result):
    """Solve layering and assembly through its task panel; wires coloured by step."""
    result["layering_panel_ok"] = run_on_structure(doc, "WireWB_SolveLayering")
    assembly = doc.getObject("Assembly")
    result["assembly"] = {"stable": assembly.Stable, "order": list(assembly.Order),
                          "steps": [s.Label for s in assembly.Group]} if assembly else None
    result["tops"] = [c.Top.Label if c.Top else None for c in doc.getObject("Structure").Group]
    result["undo_after_layering"] = doc.UndoNames[0]
    replay_layering(doc, result)
    view = Gui.activeDocument().activeView()
    view.viewIsometric()
    view.fitAll()
    view.saveImage(os.path.join(OUT, "layering.png"), 1000, 750, "White")


def replay_layering(doc, result):
    """Undo the panel's solve and run the line it recorded, as a macro replays it."""
    line = [l for l in macro_support.console_commands() if "solve_layering_in_document(" in l]
    result["recorded_layering"] = line
    order = list(doc.getObject("Assembly").Order)
    doc.undo()
    Gui.doCommand(line[-1].lstrip(">. "))
    result["replayed_order_same"] = list(doc.getObject("Assembly").Order) == order
    doc.recompute()


def stop_in_machine_bending(result):
    """As a user would: Stop once the status says the wires are being played on the machine."""
    labels = [l.text() for l in Gui.getMainWindow().findChildren(QtGui.QLabel)]
    stops = [b for b in Gui.getMainWindow().findChildren(QtGui.QPushButton) if b.text() == "Stop"]
    seen = [text for text in labels if text.startswith("machine bending of wire")]
    if seen and stops:
        result["machine_bending_status"] = seen[0]
        Gui.getMainWindow().grab().save(os.path.join(OUT, "wires-machine-bending.png"))
        stops[-1].click()
        QtCore.QTimer.singleShot(200, close_dialog)     # the "stopped" message
    elif len(result.setdefault("stop_polls", [])) < 600:
        result["stop_polls"].append(1)
        QtCore.QTimer.singleShot(20, lambda: stop_in_machine_bending(result))


def wires_scenario(doc, result):
    """Make wires through its task panel: target and rest shapes under a Wires group; first
    stopped during the machine-bending check, which leaves the document as it was."""
    before = [o.Name for o in doc.Objects]
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(doc.getObject("Structure"))
    Gui.runCommand("WireWB_MakeWires")
    QtGui.QApplication.processEvents()
    QtCore.QTimer.singleShot(20, lambda: stop_in_machine_bending(result))
    task_button("AcceptRole").click()
    QtGui.QApplication.processEvents()
    result["wires_stopped_unchanged"] = [o.Name for o in doc.Objects] == before
    result["wires_stopped_dialogs"] = list(DIALOGS)
    task_button("RejectRole").click()
    QtGui.QApplication.processEvents()
    result["wires_panel_ok"] = run_on_structure(doc, "WireWB_MakeWires")
    QtGui.QApplication.processEvents()      # the marks are coloured after Part's redraw
    wires = doc.getObject("Wires")
    result["wires"] = {"stable": wires.Stable, "report": list(wires.Report),
                       "kinds": sorted(o.Kind for o in wires.Group),
                       "marks": sum(len(o.Marks) for o in wires.Group),
                       "red_points": sum(1 for o in wires.Group if o.Kind == "Target"
                                         for c in o.ViewObject.PointColorArray if c[0] > 0.8 and c[1] < 0.1)
                       } if wires else None
    result["undo_after_wires"] = doc.UndoNames[0]
    for obj in doc.Objects:        # the wires alone, as a user looks at them
        if obj.ViewObject is not None and not (obj == wires or obj in (wires.Group if wires else [])):
            obj.ViewObject.Visibility = False
    view = Gui.activeDocument().activeView()
    view.viewIsometric()
    view.fitAll()
    view.saveImage(os.path.join(OUT, "wires.png"), 1000, 750, "White")
    for obj in doc.Objects:
        if obj.ViewObject is not None:
            obj.ViewObject.Visibility = True
    doc.undo()
    result["wires_after_undo"] = doc.getObject("Wires") is None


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


def answer_operator():
    """Answer the panel's questions as a user at the bench would: yes to cut and reload; after a
    fault, the last step made, read off the emulator as one reads it off the wire."""
    box = QtGui.QApplication.activeModalWidget()
    if isinstance(box, QtGui.QMessageBox):
        DIALOGS.append(box.text())
        box.button(QtGui.QMessageBox.Yes).click()
    elif isinstance(box, QtGui.QInputDialog):
        DIALOGS.append(box.labelText())
        box.grab().save(os.path.join(OUT, "send_fault_question.png"))
        box.setTextValue("step %d" % LAST_MADE[0])
        box.accept()


LAST_MADE = [None]


def send_with_panel(fitted, emulator):
    """Open Send to machine on the emulator's port, press OK, answer, wait for the end."""
    import time
    params = App.ParamGet("User parameter:BaseApp/Preferences/Mod/WireWorkbench/Send")
    params.SetString("Port", emulator.port)
    params.SetBool("DryRun", False)
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(fitted)
    Gui.runCommand("WireWB_SendToMachine")
    QtGui.QApplication.processEvents()
    answers = QtCore.QTimer()
    answers.timeout.connect(answer_operator)
    answers.start(200)
    started = click_task_button("AcceptRole")
    deadline = time.monotonic() + 60
    bars, done = [], []
    while time.monotonic() < deadline and not done:
        QtGui.QApplication.processEvents()
        bars = [b.value() for b in Gui.getMainWindow().findChildren(QtGui.QProgressBar)
                if b.isVisible() and b.maximum() > 1]
        labels = [l.text() for l in Gui.getMainWindow().findChildren(QtGui.QLabel) if l.isVisible()]
        done = [t for t in labels if "acknowledged" in t or "to resume" in t or "error" in t.lower()]
        time.sleep(0.02)
    answers.stop()
    spins = [b.value() for b in Gui.getMainWindow().findChildren(QtGui.QSpinBox) if b.isVisible()]
    return started, done, bars, spins


def send_scenario(fitted, result):
    """Send to machine: a Grbl emulator on a real pseudo-terminal, progress in the panel; then a
    controller that goes silent after making a feed, and the panel asking what was made."""
    import sys
    sys.path.append(os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
    from grbl_emulator import GrblEmulator
    from WireWorkbench.fabrication import exporters
    from WireWorkbench.features.machine_export import bend_program_of
    fitted.Machine = "grbl-bender"
    fitted.Document.recompute()
    with GrblEmulator() as emulator:
        result["send_started"], result["send_status"], result["send_progress"], _ = \
            send_with_panel(fitted, emulator)
        result["emulator_received"] = len(emulator.received)
        Gui.getMainWindow().grab().save(os.path.join(OUT, "send_panel.png"))
        click_task_button("RejectRole")
    lines = exporters.job_lines(bend_program_of(fitted), "grbl", "grbl-bender")
    last_feed = next(i for i, line in enumerate(lines) if line.step == 2)
    LAST_MADE[0] = 2                                    # the feed runs; its ok never comes
    with GrblEmulator(mute_at=last_feed + 3) as emulator:   # $I and $$ first, 1-based
        _, result["fault_status"], _, result["fault_spins"] = send_with_panel(fitted, emulator)
        click_task_button("RejectRole")


def scenario(result):
    import Mesh
    Gui.activateWorkbench("WireWorkbench")
    result["workbench"] = Gui.activeWorkbench().name()
    doc = App.newDocument("GuiSlicing")
    mesh = doc.addObject("Mesh::Feature", "Shape")
    mesh.Mesh = Mesh.Mesh(MESH)
    doc.recompute()
    planes = add_planes(doc, mesh, os.environ["WIREWB_GUI_PLANES"].split(";"))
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
    wires_scenario(doc, result)
    dimmed_scenario(doc, result)
    fit_scenario(doc, result)
    result["recorded"] = [l for l in macro_support.console_commands() if "WireWorkbench." in l]


macro_support.echo_commands_to_console()
macro_support.start(scenario)
