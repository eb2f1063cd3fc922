"""View providers: how each WireWorkbench object looks in the 3D view and the tree."""
import os
import zipfile
from xml.etree import ElementTree

from .. import ICONS
from ..features.base import Stateless, first_feature, is_type, set_gui_hooks

PALETTE = [(0.85, 0.33, 0.10), (0.00, 0.45, 0.74), (0.47, 0.67, 0.19), (0.49, 0.18, 0.56),
           (0.93, 0.69, 0.13), (0.30, 0.75, 0.93), (0.64, 0.08, 0.18), (0.25, 0.25, 0.25)]


def icon(name):
    return os.path.join(ICONS, name + ".svg")


class BaseViewProvider(Stateless):
    ICON = "WireWorkbench"
    FOR_TYPE = ""   # the proxy TYPE of the objects this provider shows

    def __init__(self, vobj):
        vobj.Proxy = self
        self.setup(vobj)

    def setup(self, vobj):
        """Set display defaults once, when the object is created."""

    def attach(self, vobj):
        self.Object = vobj.Object

    def getIcon(self):
        return icon(self.ICON)


def after_redraw(obj, paint):
    """Call paint(obj) once Part's own view provider has redrawn obj's new shape (which
    resets per-element colours), unless obj was deleted meanwhile (an aborted command)."""
    from PySide import QtCore
    doc_name, name = obj.Document.Name, obj.Name

    def later():
        import FreeCAD
        doc = FreeCAD.listDocuments().get(doc_name)
        current = doc.getObject(name) if doc is not None else None
        if current is not None and not current.Shape.isNull():
            paint(current)
    QtCore.QTimer.singleShot(0, later)


class ViewProviderSlicePlane(BaseViewProvider):
    ICON = "WireWB_AddSlicePlane"
    FOR_TYPE = "WireWB::SlicePlane"

    def setup(self, vobj):
        vobj.ShapeColor = (0.55, 0.70, 0.95)
        vobj.Transparency = 75
        vobj.LineColor = (0.20, 0.35, 0.75)


DIMMED = 0.82    # a left-out contour's colour is blended this far toward white


class ViewProviderContour(BaseViewProvider):
    """Coloured by its plane; a contour left out (Included false) drawn dimmed and thin."""
    ICON = "WireWB_ExtractContours"
    FOR_TYPE = "WireWB::Contour"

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
    FOR_TYPE = "WireWB::Structure"

    def claimChildren(self):
        return list(self.Object.Group)


class ViewProviderCrossing(BaseViewProvider):
    ICON = "WireWB_Crossing"
    FOR_TYPE = "WireWB::Crossing"

    def setup(self, vobj):
        color_crossing(vobj.Object)


SEGMENT_COLORS = {"line": (0.00, 0.45, 0.74), "arc": (0.93, 0.55, 0.10), "strike": (0.75, 0.10, 0.50)}


class ViewProviderFittedWire(BaseViewProvider):
    """Lines blue, interpolated arcs orange, strike-bent arcs magenta (as Tune-It's Fig. 9)."""
    ICON = "WireWB_FitForBending"
    FOR_TYPE = "WireWB::FittedWire"

    def setup(self, vobj):
        vobj.LineWidth = 5.0
        vobj.PointSize = 7.0
        vobj.PointColor = (0.1, 0.1, 0.1)

    def updateData(self, obj, prop):
        if prop in ("Shape", "SegmentKinds"):
            after_redraw(obj, self.color_segments)

    @staticmethod
    def color_segments(obj):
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
    FOR_TYPE = "WireWB::Assembly"

    def claimChildren(self):
        return list(self.Object.Group)


class ViewProviderAssemblyStep(BaseViewProvider):
    ICON = "WireWB_SolveLayering"
    FOR_TYPE = "WireWB::AssemblyStep"

    def setup(self, vobj):
        obj = vobj.Object
        vobj.LineColor = step_color(obj.Step, obj.StepCount)
        vobj.PointColor = vobj.LineColor
        vobj.LineWidth = 5.0
        vobj.PointSize = 2.0


def color_crossing(crossing):
    """Red until layered; then the colour of the step whose wire lies on top; inactive ones grey."""
    vobj = crossing.ViewObject
    if "Top" not in crossing.PropertiesList:
        vobj.PointColor, vobj.PointSize = (0.90, 0.10, 0.10), 10.0
        return
    top = crossing.Top
    steps = [o for o in (top.InList if top is not None else [])
             if is_type(o, ViewProviderAssemblyStep.FOR_TYPE) and o.Contour == top]
    vobj.PointColor = step_color(steps[0].Step, steps[0].StepCount) if steps else (0.6, 0.6, 0.6)
    vobj.PointSize = 12.0 if top is not None else 7.0


def providers_by_type(cls=BaseViewProvider):
    """{proxy TYPE: view provider class} of every provider below cls."""
    found = {}
    for sub in cls.__subclasses__():
        found.update(providers_by_type(sub))
        if sub.FOR_TYPE:
            found[sub.FOR_TYPE] = sub
    return found


def restore_view_provider(obj):
    """Give a restored object its view provider when its file has none.

    Documents written headless (the CLI, scripts) carry no view providers, and
    FreeCAD may have blocked theirs on restore: without this such a design
    opens with opaque grey planes, black contours and generic icons.
    """
    vobj = getattr(obj, "ViewObject", None)
    if vobj is None or isinstance(getattr(vobj, "Proxy", None), BaseViewProvider):
        return
    provider = providers_by_type().get(getattr(obj.Proxy, "TYPE", None))
    if provider is not None:
        provider(vobj)
    if first_feature(obj.Document) == obj:   # once per document
        show_as_saved(obj.Document)


def show_as_saved(doc):
    """Show the objects the file records as visible, when it was written without a GUI.

    FreeCAD hides every object while it restores a document and shows them
    again from GuiDocument.xml, which a headless save does not write: such a
    design would open with nothing shown.  Its Document.xml still holds each
    object's Visibility (set by the same operations as in the GUI).
    """
    try:
        with zipfile.ZipFile(doc.FileName) as archive:
            if "GuiDocument.xml" in archive.namelist():
                return
            root = ElementTree.fromstring(archive.read("Document.xml"))
    except (OSError, KeyError, zipfile.BadZipFile, ElementTree.ParseError):
        return
    for element in root.iterfind("ObjectData/Object"):
        obj = doc.getObject(element.get("name", ""))
        flag = element.find("Properties/Property[@name='Visibility']/Bool")
        if obj is not None and obj.ViewObject is not None and flag is not None:
            obj.ViewObject.Visibility = flag.get("value") == "true"


class ViewProviderWires(BaseViewProvider):
    ICON = "WireWB_MakeWires"
    FOR_TYPE = "WireWB::Wires"

    def claimChildren(self):
        return list(self.Object.Group)


REST_LOOK = ((0.45, 0.45, 0.45), 2.0)       # line colour, width of a rest shape the bender makes
REFUSED_LOOK = ((0.90, 0.05, 0.05), 4.0)    # one it does not: it would run into itself


class ViewProviderWireShape(BaseViewProvider):
    """A target shape in the contour's colour, bend points dark, and the points where a
    constraint is active (bends at alpha_max, contact angles at their bound) red; a rest
    shape thin and grey: what the bender makes before assembly; thick and red when it is
    refused (its Refused property says why)."""
    ICON = "WireWB_MakeWires"
    FOR_TYPE = "WireWB::WireShape"

    def setup(self, vobj):
        if vobj.Object.Kind == "Rest":
            vobj.PointSize = 1.0
            self.show_refusal(vobj.Object)
            return
        contour = vobj.Object.Contour
        vobj.LineColor = contour.ViewObject.LineColor if contour is not None and contour.ViewObject else PALETTE[0]
        vobj.LineWidth = 4.0
        vobj.PointColor = (0.15, 0.15, 0.15)
        vobj.PointSize = 8.0

    def updateData(self, obj, prop):
        if prop == "Shape" and obj.Kind != "Rest":
            after_redraw(obj, self.color_marks)
        elif prop == "Refused" and obj.Kind == "Rest":
            self.show_refusal(obj)

    @staticmethod
    def show_refusal(obj):
        if obj.ViewObject is not None:
            obj.ViewObject.LineColor, obj.ViewObject.LineWidth = REFUSED_LOOK if getattr(obj, "Refused", "") else REST_LOOK

    @staticmethod
    def color_marks(obj):
        marks = len(obj.Marks)
        bends = len(obj.Shape.Vertexes) - marks
        obj.ViewObject.PointColorArray = [(0.15, 0.15, 0.15)] * bends + [(0.9, 0.0, 0.0)] * marks


def _attach(obj, provider_name):
    globals()[provider_name](obj.ViewObject)


set_gui_hooks(_attach, restore_view_provider)
