"""How a TunedWire looks: machine shape grey-blue, target green, tuned points red."""
from .view_providers import BaseViewProvider

MACHINE_COLOR = (0.35, 0.45, 0.65)
TARGET_COLOR = (0.20, 0.65, 0.30)
TUNED_COLOR = (0.90, 0.10, 0.10)


class ViewProviderTunedWire(BaseViewProvider):
    ICON = "WireWB_PlanMachineBending"

    def setup(self, vobj):
        vobj.LineWidth = 4.0
        vobj.PointSize = 1.0
        vobj.ShapeColor = TUNED_COLOR

    def updateData(self, obj, prop):
        if prop == "Shape":
            from PySide import QtCore
            doc_name, name = obj.Document.Name, obj.Name
            QtCore.QTimer.singleShot(0, lambda: self.color_edges(doc_name, name))

    @staticmethod
    def color_edges(doc_name, name):
        import FreeCAD
        doc = FreeCAD.listDocuments().get(doc_name)
        obj = doc.getObject(name) if doc is not None else None
        if obj is None or obj.Shape.isNull():
            return
        machine, target = obj.Shape.childShapes()[:2]
        colors = [MACHINE_COLOR] * len(machine.Edges) + [TARGET_COLOR] * len(target.Edges)
        colors += [TUNED_COLOR] * (len(obj.Shape.Edges) - len(colors))
        obj.ViewObject.LineColorArray = colors
