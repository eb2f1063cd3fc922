"""A whole parametric design document built from a shape file, for the CLI and scripts."""
import os
import tempfile

from ..errors import WireWBError
from ..cad.freecad_env import import_freecad
from ..cad.shapes import MESH_EXTENSIONS, load_shape_file
from . import operations


def add_source(doc, shape_path):
    """The shape file as a document object: a Mesh::Feature or a Part::Feature."""
    kind, data = load_shape_file(shape_path)
    name = os.path.splitext(os.path.basename(shape_path))[0] or "Shape"
    if kind == "mesh" and os.path.splitext(shape_path)[1].lower() in MESH_EXTENSIONS:
        import Mesh
        obj = doc.addObject("Mesh::Feature", "Shape")
        obj.Mesh = Mesh.Mesh(shape_path)
    elif kind == "mesh":
        import Mesh
        points, triangles = data
        obj = doc.addObject("Mesh::Feature", "Shape")
        obj.Mesh = Mesh.Mesh([[tuple(points[i]) for i in tri] for tri in triangles])
    else:
        obj = doc.addObject("Part::Feature", "Shape")
        obj.Shape = data
    obj.Label = name
    return obj


def write_design(shape_path, planes, out_path, spacing=0.0, decorate=None):
    """Build source, planes, contours and crossings in a new document and save it to out_path.

    decorate(doc, contours, structure) may add more (a later pipeline stage's
    results) before saving.  Nothing is written when a step fails.
    """
    FreeCAD = import_freecad()
    if not os.path.isdir(os.path.dirname(os.path.abspath(out_path))):
        raise WireWBError("output folder does not exist: %s" % os.path.dirname(out_path))
    doc = FreeCAD.newDocument("WireWBDesign")
    try:
        source = add_source(doc, shape_path)
        plane_objs = [operations.add_slice_plane(source, plane) for plane in planes]
        contours, structure, _ = operations.extract_contours(plane_objs, spacing or 0.0)
        if decorate is not None:
            decorate(doc, contours, structure)
        doc.recompute()
        broken = [o.Label for o in doc.Objects if "Invalid" in o.State or "Error" in o.State]
        if broken:
            raise WireWBError("the design did not recompute: %s" % ", ".join(broken))
        # save under a new name, then rename: no half-written file, no FreeCAD backup copies
        try:
            handle, temporary = tempfile.mkstemp(suffix=".FCStd", prefix=".wirewb-",
                                                 dir=os.path.dirname(os.path.abspath(out_path)))
            os.close(handle)
            os.unlink(temporary)
            doc.saveAs(temporary)
            os.replace(temporary, os.path.abspath(out_path))
        except OSError as exc:
            raise WireWBError("cannot write %s: %s" % (out_path, exc.strerror)) from None
        return {"contours": len(contours), "crossings": structure.CrossingCount if structure else 0}
    finally:
        FreeCAD.closeDocument(doc.Name)
