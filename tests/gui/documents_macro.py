# Runs inside the FreeCAD GUI (xvfb-run freecad this.py).  Documents as a user meets them:
# a design written headless opened next to the same design made with the commands, and a
# layering that fails on a real mesh with many small contours (the dialog, then the next command).
import os
import sys

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))   # macro_support beside this file
import macro_support  # noqa: E402
from macro_support import OUT, add_planes, click_task_button  # noqa: E402

DIALOGS = []


def look(doc):
    """What each object looks like: view provider, visibility, colours, icon."""
    seen = {}
    for obj in doc.Objects:
        vobj = obj.ViewObject
        proxy = getattr(vobj, "Proxy", None)
        entry = {"provider": type(proxy).__name__ if hasattr(proxy, "getIcon") else None,
                 "icon": os.path.basename(proxy.getIcon()) if hasattr(proxy, "getIcon") else None,
                 "visible": bool(vobj.Visibility)}
        for name in ("ShapeColor", "LineColor", "PointColor", "Transparency", "LineWidth", "PointSize"):
            if name in vobj.PropertiesList:
                value = getattr(vobj, name)
                entry[name] = [round(v, 2) for v in value[:3]] if isinstance(value, tuple) else round(value, 2)
        seen[obj.Name] = entry
    return seen


def screenshot(name, view_name="viewIsometric"):
    view = Gui.activeDocument().activeView()
    getattr(view, view_name)()
    view.fitAll()
    view.saveImage(os.path.join(OUT, name), 1000, 750, "White")


def design_in_gui(mesh_path, plane_texts, name):
    """The design made with the commands: planes, Extract contours, Solve layering (OK)."""
    import Mesh
    doc = App.newDocument(name)
    mesh = doc.addObject("Mesh::Feature", "Shape")
    mesh.Mesh = Mesh.Mesh(mesh_path)
    doc.recompute()
    planes = add_planes(doc, mesh, plane_texts)
    Gui.Selection.clearSelection()
    for plane in planes:
        Gui.Selection.addSelection(plane)
    Gui.runCommand("WireWB_ExtractContours")
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(doc.getObject("Structure"))
    Gui.runCommand("WireWB_SolveLayering")
    QtGui.QApplication.processEvents()
    click_task_button("AcceptRole")
    QtGui.QApplication.processEvents()
    return doc


def headless_scenario(result):
    """The CLI's design.FCStd, the same design made with the commands, and that one reopened."""
    headless = App.openDocument(os.environ["WIREWB_GUI_DESIGN"])
    QtGui.QApplication.processEvents()
    result["headless"] = look(headless)
    result["headless_proxies"] = {o.Name: type(o.Proxy).__name__ for o in headless.Objects
                                  if getattr(o, "Proxy", None) is not None}
    # the steps draw the wires as made (here, layering only: the contours), not the layering's V's
    result["step_offsets"] = [max((p - q).Length for p, q in zip(o.Points, o.Contour.Points))
                              if len(o.Points) == len(o.Contour.Points) else -1.0
                              for o in headless.Objects if o.Name.startswith("AssemblyStep")]
    screenshot("headless_design.png")
    App.closeDocument(headless.Name)
    made = design_in_gui(os.environ["WIREWB_GUI_MESH"], os.environ["WIREWB_GUI_PLANES"].split(";"),
                         "MadeInGui")
    result["gui"] = look(made)
    screenshot("gui_design.png")
    path = os.path.join(OUT, "gui_design.FCStd")
    made.saveAs(path)
    App.closeDocument(made.Name)
    reopened = App.openDocument(path)
    QtGui.QApplication.processEvents()
    result["gui_reopened"] = look(reopened)
    App.closeDocument(reopened.Name)


def inspect_failure_dialog():
    """The failure dialog as the user first sees it: on screen, short, the report folded."""
    box = QtGui.QApplication.activeModalWidget()
    if not isinstance(box, QtGui.QMessageBox):
        return False
    if not box.property("painted"):   # look at it on the next tick, once it is drawn
        box.setProperty("painted", True)
        return False
    screen = QtGui.QApplication.desktop().availableGeometry(box)
    ok = box.button(QtGui.QMessageBox.Ok)
    ok_rect = QtCore.QRect(ok.mapToGlobal(QtCore.QPoint(0, 0)), ok.size())
    DIALOGS.append({"title": box.windowTitle(), "text": box.text(), "informative": box.informativeText(), "details": box.detailedText(),
                    "frame": [box.frameGeometry().x(), box.frameGeometry().y(),
                              box.frameGeometry().width(), box.frameGeometry().height()],
                    "screen": [screen.x(), screen.y(), screen.width(), screen.height()],
                    "fits": screen.contains(box.frameGeometry()),
                    "ok_on_screen": ok.isVisible() and screen.contains(ok_rect)})
    QtGui.QApplication.primaryScreen().grabWindow(0).save(os.path.join(OUT, "failure_screen.png"))
    box.grab().save(os.path.join(OUT, "failure_dialog.png"))
    ok.click()
    return True


def close_message_box():
    box = QtGui.QApplication.activeModalWidget()
    if isinstance(box, QtGui.QMessageBox):
        DIALOGS.append({"title": box.windowTitle(), "text": box.text()})
        box.button(QtGui.QMessageBox.Ok).click()


def failure_scenario(result):
    """Solve layering on a real mesh whose many small contours cannot stand."""
    import Mesh
    doc = App.newDocument("Failing")
    mesh = doc.addObject("Mesh::Feature", "Shape")
    mesh.Mesh = Mesh.Mesh(os.environ["WIREWB_GUI_FAIL_MESH"])
    doc.recompute()
    planes = add_planes(doc, mesh, os.environ["WIREWB_GUI_FAIL_PLANES"].split(";"))
    Gui.Selection.clearSelection()
    for plane in planes:
        Gui.Selection.addSelection(plane)
    Gui.runCommand("WireWB_ExtractContours")
    structure = doc.getObject("Structure")
    result["fail_contours"] = len(structure.Contours)
    result["fail_crossings"] = structure.CrossingCount
    result["fail_visible"] = [o.Name for o in doc.Objects if o.ViewObject.Visibility]
    undo_before, names_before = list(doc.UndoNames), [o.Name for o in doc.Objects]
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(structure)
    Gui.runCommand("WireWB_SolveLayering")
    QtGui.QApplication.processEvents()
    watcher = QtCore.QTimer()
    watcher.timeout.connect(lambda: inspect_failure_dialog() and watcher.stop())
    watcher.start(200)
    result["fail_ok_pressed"] = click_task_button("AcceptRole")   # returns once the dialog is closed
    watcher.stop()
    QtGui.QApplication.processEvents()
    result["panel_open_after_failure"] = bool(Gui.Control.activeDialog())
    result["undo_unchanged"] = list(doc.UndoNames) == undo_before
    result["objects_unchanged"] = [o.Name for o in doc.Objects] == names_before
    result["active_transaction"] = App.getActiveTransaction()
    # the next commands: the panel again, and a second task command while it is open
    Gui.runCommand("WireWB_SolveLayering")
    QtGui.QApplication.processEvents()
    result["panel_reopened"] = bool(Gui.Control.activeDialog())
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(doc.getObject("Contour"))
    QtCore.QTimer.singleShot(300, close_message_box)
    Gui.runCommand("WireWB_FitForBending")
    QtGui.QApplication.processEvents()
    result["cancelled"] = click_task_button("RejectRole")
    QtGui.QApplication.processEvents()
    result["panel_open_at_end"] = bool(Gui.Control.activeDialog())
    doc.openTransaction("Resize")   # a later edit is an undo step of its own
    planes[0].Size = 2.0
    doc.commitTransaction()
    result["undo_after_edit"] = list(doc.UndoNames[:2])


def coinciding_planes_scenario(result):
    """Extract contours refused (two planes coincide): no undo step, no transaction left open."""
    import Mesh
    doc = App.newDocument("Coinciding")
    doc.UndoMode = 1
    mesh = doc.addObject("Mesh::Feature", "Shape")
    mesh.Mesh = Mesh.Mesh(os.environ["WIREWB_GUI_MESH"])
    doc.recompute()
    planes = add_planes(doc, mesh, ["z=40", "z=40"])
    undo_before = list(doc.UndoNames)
    Gui.Selection.clearSelection()
    for plane in planes:
        Gui.Selection.addSelection(plane)
    QtCore.QTimer.singleShot(300, close_message_box)
    Gui.runCommand("WireWB_ExtractContours")
    QtGui.QApplication.processEvents()
    result["coincide_undo"] = [undo_before, list(doc.UndoNames)]
    result["coincide_transaction"] = App.getActiveTransaction()
    doc.openTransaction("Resize")
    planes[0].Size = 50.0
    doc.commitTransaction()
    result["coincide_undo_after_edit"] = list(doc.UndoNames)


def scenario(result):
    Gui.activateWorkbench("WireWorkbench")
    headless_scenario(result)
    failure_scenario(result)
    coinciding_planes_scenario(result)
    result["dialogs"] = DIALOGS


macro_support.start(scenario)
