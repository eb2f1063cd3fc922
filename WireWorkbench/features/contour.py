"""Contour: one loop of a slice plane's section, as a polyline wire.

It recomputes when its source or any slice plane of the structure moves:
every point where it passes through another plane becomes a vertex (the
crossings are among them) and resampling keeps those vertices exact.
"""
import FreeCAD as App

from ..cad import convert
from ..cad.slicing import DEFAULT_DEFLECTION, section_loops, shape_size
from ..errors import WireWBError
from ..geometry import polyline
from ..geometry.polyline import MIN_SPACING
from ..geometry.crossings import insert_plane_crossings
from ..geometry.structure import Contour as ContourData
from .base import BaseProxy, add_property, attach_view_provider
from .slice_plane import plane_of


class Contour(BaseProxy):
    TYPE = "WireWB::Contour"

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyLink", "Source", "Contour", "Mesh or solid that is cut")
        add_property(obj, "App::PropertyLink", "SlicePlane", "Contour", "Plane whose section this is")
        add_property(obj, "App::PropertyLinkList", "CrossPlanes", "Contour",
                     "The other slice planes: where the contour meets them it keeps a vertex", hidden=True)
        add_property(obj, "App::PropertyInteger", "Loop", "Contour",
                     "Which loop of the section, longest first (0 = longest)", 0)
        add_property(obj, "App::PropertyLength", "Spacing", "Contour",
                     "Resample to this point spacing (0 = keep the section's points)", 0.0)
        add_property(obj, "App::PropertyLength", "Deflection", "Contour",
                     "Chordal tolerance for curved (B-rep) sections", DEFAULT_DEFLECTION)
        add_property(obj, "App::PropertyInteger", "ContourId", "Contour",
                     "The contour's number: its id in reports, solver messages and the CLI", 0,
                     read_only=True)
        add_property(obj, "App::PropertyBool", "Included", "Contour",
                     "Use this contour as a wire of the structure (false: leave it out)", True)
        add_property(obj, "App::PropertyBool", "Closed", "Contour", "The loop is closed", True, read_only=True)
        add_property(obj, "App::PropertyVectorList", "Points", "Contour", "Polyline points", read_only=True)
        add_property(obj, "App::PropertyIntegerList", "PlaneVertices", "Contour",
                     "Indices of the points that lie on other slice planes", read_only=True, hidden=True)

    def execute(self, obj):
        data = contour_data(obj)
        obj.Closed = data.closed
        obj.Points = [App.Vector(*p) for p in data.points]
        obj.Shape = convert.polyline_wire(data.points, data.closed)

    def onChanged(self, obj, prop):
        if prop == "Spacing" and "Spacing" in obj.PropertiesList and 0 < float(obj.Spacing) < MIN_SPACING:
            obj.Spacing = MIN_SPACING   # a zero-ish spacing would make millions of points


def contour_data(obj):
    """Recompute a contour object's polyline from its source and planes (plain data)."""
    kind, shape_data = convert.source_data(obj.Source)
    if obj.SlicePlane is None:
        raise WireWBError("%s has no slice plane" % obj.Label)
    plane = plane_of(obj.SlicePlane)
    size = shape_size(kind, shape_data)
    loops = section_loops(kind, shape_data, plane, size, float(obj.Deflection) or DEFAULT_DEFLECTION)
    if obj.Loop >= len(loops):
        raise WireWBError("%s: its plane now cuts only %d loop(s), not loop %d; move the plane back "
                          "or extract the contours again" % (obj.Label, len(loops), obj.Loop))
    loop = loops[obj.Loop]
    data = ContourData(0, plane, loop.points, loop.closed, obj.Label)
    points, kept = insert_plane_crossings(data, [plane_of(p) for p in obj.CrossPlanes if p is not None],
                                          snap=1e-9 * size)
    if float(obj.Spacing) > 0:
        points, kept = polyline.resample(points, loop.closed, float(obj.Spacing), kept)
    data.points = points
    obj.PlaneVertices = [int(k) for k in kept]
    return data


def contour_of(obj, contour_id):
    """A contour object's current polyline as geometry.structure.Contour with the given id."""
    points = convert.vectors_to_array(obj.Points)
    return ContourData(contour_id, plane_of(obj.SlicePlane), points, bool(obj.Closed), obj.Label)


def make_contour(source, plane_obj, loop, cross_planes, contour_id, spacing=0.0, name="Contour"):
    obj = source.Document.addObject("Part::FeaturePython", name)
    Contour(obj)
    obj.ContourId = contour_id
    obj.Label = "Contour %d" % contour_id
    obj.Source = source
    obj.SlicePlane = plane_obj
    obj.Loop = loop
    obj.CrossPlanes = [p for p in cross_planes if p != plane_obj]
    obj.Spacing = spacing
    attach_view_provider(obj, "ViewProviderContour")
    return obj
