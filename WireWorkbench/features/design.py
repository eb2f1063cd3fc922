"""A whole parametric design document built from a shape file, for the CLI and scripts."""
import os

from ..errors import WireWBError
from ..fileio import save_document, write_all
from ..cad.freecad_env import import_freecad
from ..cad.shapes import MESH_EXTENSIONS, check_scale, load_shape_file, read_mesh, scaled_shape
from . import operations


def add_source(doc, shape_path, scale=1.0):
    """The shape file, scaled about the origin, as a document object: a Mesh::Feature or
    a Part::Feature.  A mesh file is read once."""
    FreeCAD = import_freecad()
    name = os.path.splitext(os.path.basename(shape_path))[0] or "Shape"
    if os.path.splitext(shape_path)[1].lower() in MESH_EXTENSIONS and os.path.isfile(shape_path):
        mesh = read_mesh(shape_path)
        if check_scale(scale) != 1.0:
            mesh.transform(FreeCAD.Matrix(scale, 0, 0, 0, 0, scale, 0, 0, 0, 0, scale, 0))
        obj = doc.addObject("Mesh::Feature", "Shape")
        obj.Mesh = mesh
    else:
        kind, data = load_shape_file(shape_path)
        data = scaled_shape(kind, data, scale)
        if kind == "mesh":
            import Mesh
            points, triangles = data
            obj = doc.addObject("Mesh::Feature", "Shape")
            obj.Mesh = Mesh.Mesh([[tuple(points[i]) for i in tri] for tri in triangles])
        else:
            obj = doc.addObject("Part::Feature", "Shape")
            obj.Shape = data
    obj.Label = name
    return obj


def write_design(shape_path, planes, out_path, spacing=0.0, decorate=None, scale=1.0, outputs=None,
                 make_folders=False):
    """Build source (scaled by `scale`), planes, contours and crossings in a new document
    and save it to out_path.

    decorate(doc, contours, structure) may add more (a later pipeline stage's
    results) before saving; outputs() then gives the {path: content} written
    with the design (fileio.write_all; with ``make_folders`` it makes the files' folders, out_path's
    too).  Nothing is written, and no folder made, when a step fails.
    """
    FreeCAD = import_freecad()
    if not make_folders and not os.path.isdir(os.path.dirname(os.path.abspath(out_path))):
        raise WireWBError("output folder does not exist: %s" % os.path.dirname(out_path))
    doc = FreeCAD.newDocument("WireWBDesign")
    try:
        source = add_source(doc, shape_path, scale)
        plane_objs = [operations.add_slice_plane(source, plane) for plane in planes]
        contours, structure, _ = operations.extract_contours(plane_objs, spacing or 0.0)
        if decorate is not None:
            decorate(doc, contours, structure)
        doc.recompute()
        broken = [o.Label for o in doc.Objects if "Invalid" in o.State or "Error" in o.State]
        if broken:
            raise WireWBError("the design did not recompute: %s" % ", ".join(broken))
        write_all(dict({out_path: lambda temporary: save_document(doc, temporary)},
                       **(outputs() if outputs is not None else {})), make_folders=make_folders)
        return {"contours": len(contours), "crossings": structure.CrossingCount if structure else 0}
    finally:
        FreeCAD.closeDocument(doc.Name)
