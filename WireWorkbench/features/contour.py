"""Contour: one loop of a slice plane's section, as a polyline wire.

Its polyline comes from its Sections object (features/sections.py), by
contour id; the contour carries the user's choices: Included (false: left
out of the structure, drawn dimmed) and Spacing (resampled, its crossing
points kept as exact vertices).  It never sections the shape itself.
"""
import FreeCAD as App

from ..cad import convert
from ..errors import WireWBError
from ..geometry.crossings import resample_contour
from ..geometry.polyline import MIN_SPACING
from ..geometry.structure import Contour as ContourData
from .base import BaseProxy, add_property, attach_view_provider
from .sections import sections_result
from .slice_plane import plane_of


class Contour(BaseProxy):
    TYPE = "WireWB::Contour"

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyLink", "Sections", "Contour", "The sections this contour is one of")
        add_property(obj, "App::PropertyLink", "Source", "Contour", "Mesh or solid that is cut", read_only=True)
        add_property(obj, "App::PropertyLink", "SlicePlane", "Contour", "Plane whose section this is",
                     read_only=True)
        add_property(obj, "App::PropertyLength", "Spacing", "Contour",
                     "Resample to this point spacing (0 = keep the section's points)", 0.0)
        add_property(obj, "App::PropertyInteger", "ContourId", "Contour",
                     "The contour's number: its id in reports, solver messages and the CLI", 0,
                     read_only=True)
        add_property(obj, "App::PropertyBool", "Included", "Contour",
                     "Use this contour as a wire of the structure (false: leave it out)", True)
        add_property(obj, "App::PropertyBool", "Closed", "Contour", "The loop is closed", True, read_only=True)
        add_property(obj, "App::PropertyVectorList", "Points", "Contour", "Polyline points", read_only=True)
        add_property(obj, "App::PropertyStringList", "CrossingIds", "Contour",
                     "Ids of the crossings on this contour", [], read_only=True, hidden=True)
        add_property(obj, "App::PropertyIntegerList", "CrossingVertices", "Contour",
                     "Index of each of those crossings among the points", [], read_only=True, hidden=True)

    def execute(self, obj):
        structure = sections_result(obj.Sections).structure
        if obj.ContourId not in {c.id for c in structure.contours}:
            raise WireWBError("%s: the planes now give only %d contours; move the plane back or extract "
                              "the contours again" % (obj.Label, len(structure.contours)))
        contour = structure.contour(obj.ContourId)
        if float(obj.Spacing) > 0:
            points, vertices = resample_contour(structure, obj.ContourId, float(obj.Spacing))
        else:
            points = contour.points
            vertices = {c.id: int(c.vertices[c.contours.index(obj.ContourId)])
                        for c in structure.crossings if obj.ContourId in c.contours}
        obj.Closed = bool(contour.closed)
        obj.Points = [App.Vector(*p) for p in points]
        obj.CrossingIds = list(vertices)
        obj.CrossingVertices = list(vertices.values())
        obj.Shape = convert.polyline_wire(points, contour.closed)

    def onChanged(self, obj, prop):
        if prop == "Spacing" and "Spacing" in obj.PropertiesList and 0 < float(obj.Spacing) < MIN_SPACING:
            obj.Spacing = MIN_SPACING   # a zero-ish spacing would make millions of points


def contour_of(obj):
    """A contour object's current polyline as geometry.structure.Contour (id: its ContourId)."""
    points = convert.vectors_to_array(obj.Points)
    return ContourData(obj.ContourId, plane_of(obj.SlicePlane), points, bool(obj.Closed), obj.Label)


def crossing_vertices(obj):
    """{crossing id: index among the contour object's points}."""
    return dict(zip(obj.CrossingIds, obj.CrossingVertices))


def make_contour(sections, plane_obj, contour_id, spacing=0.0, name="Contour"):
    obj = sections.Document.addObject("Part::FeaturePython", name)
    Contour(obj)
    obj.ContourId = contour_id
    obj.Label = "Contour %d" % contour_id
    obj.Sections = sections
    obj.Source = sections.Source
    obj.SlicePlane = plane_obj
    obj.Spacing = spacing
    attach_view_provider(obj, "ViewProviderContour")
    return obj
