"""Structure (a group of Crossing objects) and Crossing: where two contours meet.

A Crossing finds itself: the index-th crossing of its two contours, ordered
along the line where their planes meet.  Objects are created by commands,
never during a recompute; when a moved plane removes a crossing, that
Crossing says so instead of silently pointing elsewhere.
"""
import collections

import FreeCAD as App
import numpy as np
import Part

from ..cad import convert
from ..cad.slicing import crossing_tolerance, shape_size
from ..errors import WireWBError
from ..geometry.crossings import build_structure, find_crossings
from .base import BaseProxy, add_property, attach_view_provider
from .contour import contour_of


def default_tolerance(contour_objs):
    """The slicing's crossing tolerance for these contours' source (see cad.slicing)."""
    kind, data = convert.source_data(contour_objs[0].Source)
    deflection = max(float(c.Deflection) for c in contour_objs)
    return crossing_tolerance(kind, shape_size(kind, data), deflection)


class Structure(BaseProxy):
    TYPE = "WireWB::Structure"

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyLinkList", "Contours", "Structure", "Contours of the sculpture")
        add_property(obj, "App::PropertyLength", "Tolerance", "Structure",
                     "Two contours within this distance on their planes' common line cross", 1e-4)
        add_property(obj, "App::PropertyInteger", "CrossingCount", "Structure",
                     "Crossings found at the last recompute", 0, read_only=True)
        add_property(obj, "App::PropertyStringList", "Touches", "Structure",
                     "Contours that touch without crossing (reported, not counted)", [], read_only=True)

    def execute(self, obj):
        data = structure_data(obj)
        obj.CrossingCount = len(data.crossings)
        shown = sum(1 for c in obj.Group if c.ContourA is not None and c.ContourA.Included
                    and c.ContourB is not None and c.ContourB.Included)
        if shown != obj.CrossingCount:   # a moved plane made or removed crossings
            App.Console.PrintWarning("%s: the contours now cross %d times but %d Crossing objects "
                                     "follow them; extract the contours again\n"
                                     % (obj.Label, obj.CrossingCount, shown))
        obj.Touches = ["contours %s near (%.3f, %.3f, %.3f), gap %.3g mm"
                       % (t["contours"], *t["point"], t["gap"]) for t in data.touches]


def included_contours(obj):
    """The Structure's contours that the user kept (Included), in order."""
    return [c for c in obj.Contours if c is not None and c.Included]


def contours_by_id(obj):
    """{ContourId: contour object} of the included contours: the ids the solver reports."""
    return {c.ContourId: c for c in included_contours(obj)}


def structure_data(obj):
    """The Structure's included contours, with their ContourId as id, and their crossings."""
    contours = [contour_of(c, contour_id) for contour_id, c in contours_by_id(obj).items()]
    return build_structure(contours, float(obj.Tolerance))


class Crossing(BaseProxy):
    TYPE = "WireWB::Crossing"

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyLink", "ContourA", "Crossing", "First contour")
        add_property(obj, "App::PropertyLink", "ContourB", "Crossing", "Second contour")
        add_property(obj, "App::PropertyInteger", "Index", "Crossing",
                     "Which crossing of these two contours, along their planes' common line", 0)
        add_property(obj, "App::PropertyLength", "Tolerance", "Crossing", "Matching tolerance", 1e-4)
        add_property(obj, "App::PropertyVector", "Point", "Crossing", "Crossing point x_c", read_only=True)

    def execute(self, obj):
        if obj.ContourA is None or obj.ContourB is None:
            raise WireWBError("%s lost one of its contours; delete it or extract the contours again" % obj.Label)
        if not (obj.ContourA.Included and obj.ContourB.Included):
            obj.Shape = Part.Shape()   # a left-out contour: no contact here
            return
        crossings = pair_crossings(obj.ContourA, obj.ContourB, float(obj.Tolerance))
        if obj.Index >= len(crossings):
            raise WireWBError("%s: contours %s and %s now cross %d time(s); extract the contours again"
                              % (obj.Label, obj.ContourA.Label, obj.ContourB.Label, len(crossings)))
        obj.Point = App.Vector(*crossings[obj.Index])
        obj.Shape = Part.Vertex(obj.Point)


def pair_crossings(contour_a, contour_b, tolerance):
    """Crossing points of two contour objects, ordered along their planes' common line."""
    a, b = contour_of(contour_a, 1), contour_of(contour_b, 2)
    found, _ = find_crossings([a, b], tolerance)
    direction = np.cross(a.plane.normal, b.plane.normal)
    return sorted((f[2] for f in found), key=lambda p: float(p @ direction))


def make_structure(doc, contour_objs, name="Structure"):
    """A Structure group over the contours with one Crossing object per crossing found now."""
    if len(contour_objs) < 2:
        raise WireWBError("a structure needs at least two contours; select more contours or add a plane")
    group = doc.addObject("App::DocumentObjectGroupPython", name)
    Structure(group)
    group.Contours = contour_objs
    group.Tolerance = default_tolerance(contour_objs)
    attach_view_provider(group, "ViewProviderStructure")
    data = structure_data(group)
    by_id = contours_by_id(group)
    for (id_a, id_b), index in _indices_per_pair(data):
        crossing = doc.addObject("Part::FeaturePython", "Crossing")
        Crossing(crossing)
        crossing.ContourA, crossing.ContourB = by_id[id_a], by_id[id_b]
        crossing.Index = index
        crossing.Tolerance = group.Tolerance
        crossing.Label = "Crossing %d-%d.%d" % (id_a, id_b, index + 1)
        attach_view_provider(crossing, "ViewProviderCrossing")
        group.addObject(crossing)
    return group


def _indices_per_pair(data):
    """((contour a, contour b), k) numbering each pair's crossings 0, 1, ..."""
    seen = collections.Counter()
    for crossing in data.crossings:
        pair = tuple(crossing.contours)
        yield pair, seen[pair]
        seen[pair] += 1
