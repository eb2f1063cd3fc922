# Runs inside the FreeCAD GUI (xvfb-run freecad this.py): opens a solved design, presses
# "Make instructions" as a user would, and saves a screenshot of a TechDraw page.
import json
import os
import sys

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))   # macro_support beside this file
import macro_support  # noqa: E402
from macro_support import OUT, click_task_button  # noqa: E402

DESIGN = os.environ["WIREWB_GUI_DESIGN"]


def task_line_edit():
    for edit in Gui.getMainWindow().findChildren(QtGui.QLineEdit):
        if edit.isVisible() and edit.text().endswith(".pdf"):
            return edit
    return None


def human_bending_scenario(doc, result):
    """A wire whose bend program has a tuned point (the BendProgram property's contract): its
    human-bending sheet through the same command."""
    program = {"format": "wirewb-bend-program", "version": 1, "units": {"length": "mm", "angle": "deg"},
               "wire": {"material": "steel-3mm", "diameter": 3.0}, "machine": "tuneit-desktop",
               "steps": [{"op": "feed", "length": 80.0}, {"op": "bend", "angle": 40.0},
                         {"op": "feed", "length": 50.0}, {"op": "cut"}],
               "tuned": [{"step": 1, "machine_angle": 40.0, "target_angle": 90.0}]}
    wire = doc.addObject("App::FeaturePython", "TunedHook")
    wire.addProperty("App::PropertyString", "BendProgram", "Output", "")
    wire.BendProgram = json.dumps(program)
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(wire)
    Gui.runCommand("WireWB_MakeInstructions")
    QtGui.QApplication.processEvents()
    task_line_edit().setText(os.path.join(OUT, "gui-human-bending.pdf"))
    result["human_bending_accepted"] = click_task_button("AcceptRole")
    QtGui.QApplication.processEvents()
    group = doc.getObject("HumanBendingTunedHook")
    pages = list(group.Group) if group else []
    result["human_bending_pages"] = [p.Label for p in pages]
    pages[1].ViewObject.doubleClicked()
    for _ in range(30):
        QtGui.QApplication.processEvents()
    Gui.SendMsgToActiveView("ViewFit")
    for _ in range(30):
        QtGui.QApplication.processEvents()
    Gui.getMainWindow().grab().save(os.path.join(OUT, "techdraw-human-bending.png"))


def scenario(result):
    Gui.activateWorkbench("WireWorkbench")
    doc = App.openDocument(DESIGN)
    Gui.runCommand("WireWB_MakeInstructions")
    QtGui.QApplication.processEvents()
    edit = task_line_edit()
    result["default_pdf"] = edit.text() if edit else None
    edit.setText(os.path.join(OUT, "gui-assembly.pdf"))
    result["accepted"] = click_task_button("AcceptRole")
    QtGui.QApplication.processEvents()
    group = doc.getObject("AssemblyInstructions")
    pages = list(group.Group) if group else []
    result["pages"] = [p.Label for p in pages]
    result["templates"] = [os.path.basename(p.Template.Template) for p in pages[:1]]
    result["views"] = [[v.TypeId for v in p.Views] for p in pages]
    result["broken"] = [o.Label for o in doc.Objects if "Invalid" in o.State or "Error" in o.State]
    result["undo"] = doc.UndoNames[:1]
    result["editable"] = dict(pages[0].Template.EditableTexts) if pages else {}
    step = pages[3]   # step 3: a wire with crossings
    step.ViewObject.doubleClicked()
    for _ in range(30):
        QtGui.QApplication.processEvents()
    Gui.SendMsgToActiveView("ViewFit")
    for _ in range(30):
        QtGui.QApplication.processEvents()
    result["active_view"] = Gui.getMainWindow().findChild(QtGui.QMdiArea).activeSubWindow().windowTitle()
    Gui.getMainWindow().grab().save(os.path.join(OUT, "techdraw.png"))
    try:
        import TechDrawGui
        TechDrawGui.exportPageAsSvg(step, os.path.join(OUT, "techdraw-step.svg"))
    except Exception as exc:  # the export is extra evidence, not what the test is about
        result["svg_export"] = str(exc)
    human_bending_scenario(doc, result)
    doc.saveAs(os.path.join(OUT, "with-pages.FCStd"))
    result["recorded"] = [l for l in macro_support.console_commands() if "WireWorkbench." in l]


macro_support.echo_commands_to_console()
macro_support.start(scenario)
