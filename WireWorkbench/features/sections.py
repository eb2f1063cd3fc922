"""Sections: every contour and crossing of a shape's slice planes, in one recompute.

The one feature that slices (geometry.sectioning.slice_source on the cad
layer's shape source, the mesh converted once): Contour and Crossing objects
show its result by contour id and crossing id and carry the user's choices
(Included, Spacing); they never section the shape themselves.  Moving a plane
recomputes this feature once, one section per plane.
"""
import json

from ..cad.slicing import DEFAULT_DEFLECTION, source_of
from ..errors import WireWBError
from ..geometry.sectioning import SliceResult, slice_source
from ..geometry.structure import Structure
from .base import BaseProxy, add_property
from .slice_plane import plane_of

_parsed = {}    # (document, object name) -> (Result text, SliceResult): JSON read once per change


class Sections(BaseProxy):
    TYPE = "WireWB::Sections"

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyLink", "Source", "Sections", "Mesh or solid that is cut")
        add_property(obj, "App::PropertyLinkList", "SlicePlanes", "Sections", "The planes that cut it, in order")
        add_property(obj, "App::PropertyLength", "Deflection", "Sections",
                     "Chordal tolerance for curved (B-rep) sections", DEFAULT_DEFLECTION)
        add_property(obj, "App::PropertyInteger", "ContourCount", "Sections", "Contours found", 0, read_only=True)
        add_property(obj, "App::PropertyInteger", "CrossingCount", "Sections", "Crossings found", 0,
                     read_only=True)
        add_property(obj, "App::PropertyStringList", "Warnings", "Sections", "What the slicing noticed", [],
                     read_only=True)
        add_property(obj, "App::PropertyString", "Result", "Sections",
                     "The contours and crossings (JSON, as wirewb slice writes them)", "", read_only=True,
                     hidden=True)

    def execute(self, obj):
        store_result(obj, compute_sections(obj))


def compute_sections(obj):
    """The SliceResult of a Sections object's source and planes (raises WireWBError)."""
    planes = [p for p in obj.SlicePlanes if p is not None]
    if not planes:
        raise WireWBError("%s has no slice planes; add one with 'Add slice plane'" % obj.Label)
    source = source_of(obj.Source, float(obj.Deflection) or DEFAULT_DEFLECTION)
    return slice_source(source, [plane_of(p) for p in planes], plane_names=[p.Label for p in planes])


def store_result(obj, result):
    data = result.structure.to_json()
    data["plane_of_contour"] = {str(k): v for k, v in result.plane_of_contour.items()}
    obj.Result = json.dumps(data)
    obj.ContourCount = len(result.structure.contours)
    obj.CrossingCount = len(result.structure.crossings)
    obj.Warnings = list(result.warnings)
    _parsed[(obj.Document.Name, obj.Name)] = (obj.Result, result)


def sections_result(obj):
    """The SliceResult a Sections object holds (from its last recompute, saved with the file)."""
    if obj is None:
        raise WireWBError("this contour lost its Sections object; extract the contours again")
    key = (obj.Document.Name, obj.Name)
    cached = _parsed.get(key)
    if cached is not None and cached[0] == obj.Result:
        return cached[1]
    if not obj.Result:
        raise WireWBError("%s has not been computed yet; recompute the document" % obj.Label)
    data = json.loads(obj.Result)
    result = SliceResult(Structure.from_json(data), list(obj.Warnings),
                         {int(k): v for k, v in data["plane_of_contour"].items()})
    _parsed[key] = (obj.Result, result)
    return result


def make_sections(source, plane_objs, name="Sections"):
    """A Sections object for the planes, computed now (WireWBError when a plane misses):
    no later recompute runs it again unless a plane or the source changes."""
    obj = source.Document.addObject("App::FeaturePython", name)
    Sections(obj)
    obj.Source = source
    obj.SlicePlanes = list(plane_objs)
    store_result(obj, compute_sections(obj))
    obj.purgeTouched()
    return obj

