"""SlicePlane: a parametric plane the user places (Placement) to cut a shape into contours."""
import FreeCAD as App
import Part

from ..cad import convert
from .base import BaseProxy, add_property, attach_view_provider


class SlicePlane(BaseProxy):
    TYPE = "WireWB::SlicePlane"

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyLink", "Source", "Slice", "Mesh or solid this plane cuts")
        add_property(obj, "App::PropertyLength", "Size", "Slice",
                     "Edge length of the square shown in the 3D view (display only)", 100.0)

    def execute(self, obj):
        size = float(obj.Size) or 100.0
        face = Part.makePlane(size, size, App.Vector(-size / 2, -size / 2, 0))
        face.Placement = obj.Placement
        obj.Shape = face


def plane_of(obj):
    """The geometry.structure.Plane of a SlicePlane object (its placed xy plane)."""
    return convert.placement_plane(obj.Placement)


def make_slice_plane(source, placement=None, name="SlicePlane"):
    doc = source.Document
    obj = doc.addObject("Part::FeaturePython", name)
    SlicePlane(obj)
    obj.Source = source
    box = source.Mesh.BoundBox if source.isDerivedFrom("Mesh::Feature") else source.Shape.BoundBox
    obj.Size = 1.2 * max(box.XLength, box.YLength, box.ZLength, 1.0)
    obj.Placement = placement or App.Placement(box.Center, App.Rotation())
    attach_view_provider(obj, "ViewProviderSlicePlane")
    obj.recompute()
    return obj
