"""What every GUI macro of the tests shares: the task panel's buttons, and a run that always
writes result.json, closes its documents (FreeCAD 1.0.0 crashes quitting with one open) and
quits, whatever the scenario did."""
import json
import os
import traceback

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

OUT = os.environ["WIREWB_GUI_OUT"]


def task_button(role):
    """The open task panel's visible button of a role (AcceptRole: OK, RejectRole: Cancel)."""
    for box in Gui.getMainWindow().findChildren(QtGui.QDialogButtonBox):
        for button in box.buttons():
            if box.buttonRole(button) == getattr(QtGui.QDialogButtonBox, role) and button.isVisible():
                return button
    return None


def click_task_button(role):
    """Press OK or Cancel of the open task panel, as a user would; True if there was one."""
    button = task_button(role)
    if button is not None:
        button.click()
    return button is not None


def echo_commands_to_console():
    """FreeCAD echoes each recorded command in the Python console (as into a macro being
    recorded) when this preference is on."""
    App.ParamGet("User parameter:BaseApp/Preferences/Macro").SetBool("ScriptToPyConsole", True)


def console_commands():
    """The lines of the Python console, where FreeCAD echoes what a macro would record."""
    console = Gui.getMainWindow().findChild(QtGui.QPlainTextEdit, "Python console")
    return console.toPlainText().splitlines() if console is not None else []


def add_planes(doc, mesh, texts):
    """Slice planes on the mesh through "Add slice plane", each moved to its text ("z=40")."""
    from WireWorkbench.cad.convert import plane_placement
    from WireWorkbench.geometry.planes import parse_plane
    planes = []
    for text in texts:
        Gui.Selection.clearSelection()
        Gui.Selection.addSelection(mesh)
        Gui.runCommand("WireWB_AddSlicePlane")
        plane = Gui.Selection.getSelection()[0]
        plane.Placement = plane_placement(parse_plane(text))
        planes.append(plane)
    doc.recompute()
    return planes


def start(scenario, result=None):
    """Run scenario(result) once the GUI is up; result["ok"] is True only if it returned."""
    result = {"ok": False} if result is None else result

    def run():
        try:
            scenario(result)
            result["ok"] = True
        except Exception:
            traceback.print_exc()
        finally:
            with open(os.path.join(OUT, "result.json"), "w") as handle:
                json.dump(result, handle, indent=1)
            for name in list(App.listDocuments()):
                App.closeDocument(name)
            QtGui.QApplication.quit()
    QtCore.QTimer.singleShot(1000, run)
