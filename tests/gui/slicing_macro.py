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
        result["ok"] = True
    except Exception:
        traceback.print_exc()
    finally:
        with open(os.path.join(OUT, "result.json"), "w") as handle:
            json.dump(result, handle)
        QtGui.QApplication.quit()


QtCore.QTimer.singleShot(1000, run)
