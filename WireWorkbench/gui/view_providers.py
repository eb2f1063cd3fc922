"""View providers: how each WireWorkbench object looks in the 3D view and the tree."""
import os

from .. import ICONS
from ..features.base import Stateless, set_view_provider_factory

PALETTE = [(0.85, 0.33, 0.10), (0.00, 0.45, 0.74), (0.47, 0.67, 0.19), (0.49, 0.18, 0.56),
           (0.93, 0.69, 0.13), (0.30, 0.75, 0.93), (0.64, 0.08, 0.18), (0.25, 0.25, 0.25)]


def icon(name):
    return os.path.join(ICONS, name + ".svg")


class BaseViewProvider(Stateless):
    ICON = "WireWorkbench"

    def __init__(self, vobj):
        vobj.Proxy = self
        self.setup(vobj)

    def setup(self, vobj):
        """Set display defaults once, when the object is created."""

    def attach(self, vobj):
        self.Object = vobj.Object

    def getIcon(self):
        return icon(self.ICON)


class ViewProviderSlicePlane(BaseViewProvider):
    ICON = "WireWB_AddSlicePlane"

    def setup(self, vobj):
        vobj.ShapeColor = (0.55, 0.70, 0.95)
        vobj.Transparency = 75
        vobj.LineColor = (0.20, 0.35, 0.75)


DIMMED = 0.82    # a left-out contour's colour is blended this far toward white


class ViewProviderContour(BaseViewProvider):
    """Coloured by its plane; a contour left out (Included false) drawn dimmed and thin."""
    ICON = "WireWB_ExtractContours"

    def onDelete(self, vobj, subelements):
        from ..features.operations import remove_crossings_of
        remove_crossings_of(vobj.Object)
        return True

    def setup(self, vobj):
        self.show_inclusion(vobj)

    def updateData(self, obj, prop):
        if prop == "Included" and obj.ViewObject is not None:
            self.show_inclusion(obj.ViewObject)

    @staticmethod
    def show_inclusion(vobj):
        obj = vobj.Object
        plane = obj.SlicePlane
        index = plane.Document.Objects.index(plane) if plane is not None else 0
        colour = PALETTE[index % len(PALETTE)]
        included = getattr(obj, "Included", True)
        if not included:
            colour = tuple(c + DIMMED * (1.0 - c) for c in colour)
        vobj.LineColor = colour
        vobj.LineWidth = 4.0 if included else 1.5
        vobj.PointColor = colour
        vobj.PointSize = 2.0


class ViewProviderStructure(BaseViewProvider):
    ICON = "WireWB_Structure"

    def claimChildren(self):
        return list(self.Object.Group)


class ViewProviderCrossing(BaseViewProvider):
    ICON = "WireWB_Crossing"

    def setup(self, vobj):
        vobj.PointColor = (0.90, 0.10, 0.10)
        vobj.PointSize = 10.0


SEGMENT_COLORS = {"line": (0.00, 0.45, 0.74), "arc": (0.93, 0.55, 0.10), "strike": (0.75, 0.10, 0.50)}


class ViewProviderFittedWire(BaseViewProvider):
    """Lines blue, interpolated arcs orange, strike-bent arcs magenta (as Tune-It's Fig. 9)."""
    ICON = "WireWB_FitForBending"

    def setup(self, vobj):
        vobj.LineWidth = 5.0
        vobj.PointSize = 7.0
        vobj.PointColor = (0.1, 0.1, 0.1)

    def updateData(self, obj, prop):
        if prop in ("Shape", "SegmentKinds"):
            # Part's own view provider redraws the new shape after this call and resets
            # per-edge colors: colour the edges once it has
            from PySide import QtCore
            doc_name, name = obj.Document.Name, obj.Name
            QtCore.QTimer.singleShot(0, lambda: self.color_segments(doc_name, name))

    @staticmethod
    def color_segments(doc_name, name):
        import FreeCAD
        doc = FreeCAD.listDocuments().get(doc_name)
        obj = doc.getObject(name) if doc is not None else None
        if obj is None:   # deleted meanwhile (an aborted Fit for bending)
            return
        kinds = list(obj.SegmentKinds)
        if not obj.Shape.isNull() and len(kinds) == len(obj.Shape.Edges):
            obj.ViewObject.LineColorArray = [SEGMENT_COLORS.get(k, SEGMENT_COLORS["line"]) for k in kinds]


def step_color(step, count):
    """Assembly steps from blue (first) through green to red (last)."""
    stops = [(0.13, 0.40, 0.80), (0.20, 0.70, 0.35), (0.95, 0.70, 0.10), (0.85, 0.15, 0.15)]
    t = 0.0 if count <= 1 else (step - 1) / (count - 1) * (len(stops) - 1)
    low = min(int(t), len(stops) - 2)
    f = t - low
    return tuple(a + f * (b - a) for a, b in zip(stops[low], stops[low + 1]))


class ViewProviderAssembly(BaseViewProvider):
    ICON = "WireWB_SolveLayering"

    def claimChildren(self):
        return list(self.Object.Group)


class ViewProviderAssemblyStep(BaseViewProvider):
    ICON = "WireWB_SolveLayering"

    def setup(self, vobj):
        obj = vobj.Object
        vobj.LineColor = step_color(obj.Step, obj.StepCount)
        vobj.PointColor = vobj.LineColor
        vobj.LineWidth = 5.0
        vobj.PointSize = 2.0


def color_crossings_by_top(assembly, crossings):
    """A crossing point takes the colour of the step whose wire lies on top; inactive ones grey."""
    step_of = {step.Contour.Name: (step.Step, step.StepCount) for step in assembly.Group}
    for crossing in crossings:
        top = getattr(crossing, "Top", None)
        on_top = top is not None and top.Name in step_of
        crossing.ViewObject.PointColor = step_color(*step_of[top.Name]) if on_top else (0.6, 0.6, 0.6)
        crossing.ViewObject.PointSize = 12.0 if top is not None else 7.0


def _attach(obj, provider_name):
    globals()[provider_name](obj.ViewObject)


set_view_provider_factory(_attach)
