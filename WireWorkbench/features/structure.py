"""Structure (a group of Crossing objects) and Crossing: where two contours meet.

Both show what their Sections object computed (features/sections.py): a
Crossing is the crossing with its id, "a-b.k" (geometry.structure.Crossing:
the contour pair and its rank along their planes' common line).  Objects
are created by commands, never during a recompute; when a moved plane
removes a crossing, that Crossing says so instead of silently pointing
elsewhere.
"""
import FreeCAD as App
import Part

from ..errors import WireWBError
from ..geometry.structure import Crossing as CrossingData
from ..geometry.structure import Structure as StructureData
from ..geometry.structure import crossing_id
from .base import BaseProxy, add_property, attach_view_provider
from .contour import contour_of, crossing_vertices
from .sections import sections_result


class Structure(BaseProxy):
    TYPE = "WireWB::Structure"

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyLinkList", "Contours", "Structure", "Contours of the sculpture")
        add_property(obj, "App::PropertyInteger", "CrossingCount", "Structure",
                     "Crossings among the included contours at the last recompute", 0, read_only=True)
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
    """The Structure's included contours (as each contour object shows it, resampled to its
    spacing) and their crossings from the Sections result, by id: plain data."""
    chosen = included_contours(obj)
    if not chosen:
        return StructureData([], [])
    sliced = sections_result(chosen[0].Sections).structure
    vertices = {c.ContourId: crossing_vertices(c) for c in chosen}
    crossings = [CrossingData(x.contours, x.point, (vertices[x.contours[0]][x.id], vertices[x.contours[1]][x.id]),
                              x.index)
                 for x in sliced.crossings if x.contours[0] in vertices and x.contours[1] in vertices]
    touches = [t for t in sliced.touches if set(t["contours"]) <= set(vertices)]
    return StructureData([contour_of(c) for c in chosen], crossings, touches)


class Crossing(BaseProxy):
    TYPE = "WireWB::Crossing"

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyLink", "ContourA", "Crossing", "First contour")
        add_property(obj, "App::PropertyLink", "ContourB", "Crossing", "Second contour")
        add_property(obj, "App::PropertyInteger", "Index", "Crossing",
                     "Which crossing of these two contours, along their planes' common line", 0)
        add_property(obj, "App::PropertyString", "CrossingId", "Crossing",
                     "The crossing's id in reports: contour a-contour b.k", "", read_only=True)
        add_property(obj, "App::PropertyVector", "Point", "Crossing", "Crossing point x_c", read_only=True)

    def execute(self, obj):
        if obj.ContourA is None or obj.ContourB is None:
            raise WireWBError("%s lost one of its contours; delete it or extract the contours again" % obj.Label)
        if not (obj.ContourA.Included and obj.ContourB.Included):
            obj.Shape = Part.Shape()   # a left-out contour: no contact here
            return
        obj.CrossingId = crossing_id((obj.ContourA.ContourId, obj.ContourB.ContourId), obj.Index)
        found = {c.id: c for c in sections_result(obj.ContourA.Sections).structure.crossings}
        if obj.CrossingId not in found:
            raise WireWBError("%s: contours %s and %s no longer cross there; extract the contours again"
                              % (obj.Label, obj.ContourA.Label, obj.ContourB.Label))
        obj.Point = App.Vector(*found[obj.CrossingId].point)
        obj.Shape = Part.Vertex(obj.Point)


def make_structure(doc, contour_objs, name="Structure"):
    """A Structure group over the contours with one Crossing object per crossing among them."""
    if len(contour_objs) < 2:
        raise WireWBError("a structure needs at least two contours; select more contours or add a plane")
    group = doc.addObject("App::DocumentObjectGroupPython", name)
    Structure(group)
    group.Contours = contour_objs
    attach_view_provider(group, "ViewProviderStructure")
    by_id = {c.ContourId: c for c in contour_objs}
    for found in sections_result(contour_objs[0].Sections).structure.crossings:
        if not (found.contours[0] in by_id and found.contours[1] in by_id):
            continue
        crossing = doc.addObject("Part::FeaturePython", "Crossing")
        Crossing(crossing)
        crossing.ContourA, crossing.ContourB = by_id[found.contours[0]], by_id[found.contours[1]]
        crossing.Index = found.index
        crossing.CrossingId = found.id
        crossing.Label = "Crossing %s" % found.id
        attach_view_provider(crossing, "ViewProviderCrossing")
        group.addObject(crossing)
    return group
