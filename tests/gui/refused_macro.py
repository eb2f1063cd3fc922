# Runs inside the FreeCAD GUI (xvfb-run freecad this.py).  A design whose rest shapes include
# wires that run into themselves (sphere.ply, written by `wirewb planar`): how the refused ones
# look in the 3D view, and that clearing the refusal gives back the plain look.
import os
import sys

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))   # macro_support beside this file
import macro_support  # noqa: E402
from macro_support import OUT  # noqa: E402


def rest_looks(doc):
    """{contour id: (refused, line colour, line width, visible)} of the rest shapes."""
    return {str(o.Contour.ContourId): [bool(o.Refused), [round(v, 2) for v in o.ViewObject.LineColor[:3]],
                                       round(o.ViewObject.LineWidth, 1), bool(o.ViewObject.Visibility)]
            for o in doc.Objects if getattr(o, "Kind", "") == "Rest"}


def screenshot(name, only=None):
    """The 3D view, isometric; with `only`, the other objects (not groups, whose visibility
    is their children's) hidden for the picture."""
    doc = App.ActiveDocument
    hidden = []
    if only is not None:
        for obj in doc.Objects:
            if obj.ViewObject is not None and obj.ViewObject.Visibility and obj not in only \
                    and not hasattr(obj, "Group"):
                obj.ViewObject.Visibility = False
                hidden.append(obj)
    view = Gui.activeDocument().activeView()
    view.viewIsometric()
    view.fitAll()
    QtGui.QApplication.processEvents()
    view.saveImage(os.path.join(OUT, name), 1000, 750, "White")
    for obj in hidden:
        obj.ViewObject.Visibility = True


def scenario(result):
    Gui.activateWorkbench("WireWorkbench")
    doc = App.openDocument(os.environ["WIREWB_GUI_DESIGN"])
    QtGui.QApplication.processEvents()
    result["opened"] = rest_looks(doc)
    rests = [o for o in doc.Objects if getattr(o, "Kind", "") == "Rest"]
    screenshot("refused_design.png")
    screenshot("refused_rest_shapes.png", rests)
    refused = [o for o in rests if o.Refused]
    refused[0].Refused = ""            # as after a repair: the plain look comes back
    QtGui.QApplication.processEvents()
    result["cleared"] = rest_looks(doc)
    path = os.path.join(OUT, "refused_saved.FCStd")
    refused[0].Refused = "refused again"
    doc.saveAs(path)
    App.closeDocument(doc.Name)
    reopened = App.openDocument(path)
    QtGui.QApplication.processEvents()
    result["reopened"] = rest_looks(reopened)


macro_support.start(scenario)
