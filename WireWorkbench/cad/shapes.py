"""FreeCAD shapes in, plain numpy data out: meshes, B-rep solids, files."""
import contextlib
import itertools
import os

import numpy as np

from ..errors import WireWBError
from ..geometry.mesh_files import check_mesh_file, merge_coincident_vertices
from ..limits import check_coordinates
from .freecad_env import import_freecad

MESH_EXTENSIONS = (".obj", ".stl", ".off", ".ply", ".ast", ".bms")   # FreeCAD writes AMF, never reads it
BREP_EXTENSIONS = (".step", ".stp", ".iges", ".igs", ".brep", ".brp")
SHAPE_EXTENSIONS = MESH_EXTENSIONS + BREP_EXTENSIONS + (".fcstd",)


def mesh_arrays(mesh, where="the mesh"):
    """(points (N, 3), triangles (T, 3)) of a Mesh.Mesh, by index topology, with coincident
    vertices merged (FreeCAD merges them for STL only)."""
    points, facets = mesh.Topology
    if not facets:
        raise WireWBError("the mesh has no triangles")
    # fromiter over the flattened sequences: about twice as fast as building tuples
    flat_points = itertools.chain.from_iterable(points)
    flat_facets = itertools.chain.from_iterable(facets)
    points, triangles = merge_coincident_vertices(
        check_coordinates(np.fromiter(flat_points, float, count=3 * len(points)).reshape(-1, 3), where),
        np.fromiter(flat_facets, np.int64, count=3 * len(facets)).reshape(-1, 3))
    if not len(triangles):
        raise WireWBError("%s has no triangle with three distinct corners" % where)
    return points, triangles


def load_shape_file(path):
    """Read a shape file: returns ("mesh", (points, triangles)) or ("brep", Part.Shape)."""
    if not os.path.isfile(path):
        raise WireWBError("no such file: %s" % path)
    ext = os.path.splitext(path)[1].lower()
    if ext not in SHAPE_EXTENSIONS:
        raise WireWBError("%s: unsupported file type '%s'; use one of %s"
                          % (path, ext, ", ".join(e[1:].upper() for e in SHAPE_EXTENSIONS)))
    import_freecad()
    if ext in MESH_EXTENSIONS:
        import Mesh
        check_mesh_file(path)   # FreeCAD hangs on some malformed files
        try:
            mesh = Mesh.Mesh(path)
        except Exception as exc:  # FreeCAD raises bare Exceptions for unreadable files
            raise WireWBError("%s is not a readable mesh: %s" % (path, exc)) from None
        if mesh.CountFacets == 0:
            raise WireWBError("%s is not a mesh: no triangles could be read" % path)
        return "mesh", mesh_arrays(mesh, path)
    if ext == ".fcstd":
        return shape_from_document(path)
    import Part
    try:
        shape = Part.read(path)
    except Exception as exc:
        raise WireWBError("%s is not a readable CAD file: %s" % (path, exc)) from None
    return "brep", _check_brep(shape, path)


def _check_brep(shape, where):
    if shape.isNull() or not shape.Faces:
        raise WireWBError("%s holds no faces to slice" % where)
    return shape


@contextlib.contextmanager
def opened_document(path):
    """A FreeCAD document opened hidden to read from, closed again unchanged."""
    FreeCAD = import_freecad()
    try:
        doc = FreeCAD.openDocument(path, True)   # 'hidden': FreeCAD 0.20 and later
    except Exception as exc:  # FreeCAD raises bare Exceptions for unreadable files
        raise WireWBError("%s is not a readable FreeCAD document: %s" % (path, exc)) from None
    try:
        yield doc
    finally:
        FreeCAD.closeDocument(doc.Name)


def shape_from_document(path):
    """The first mesh or solid/shell of a FreeCAD document, without changing it."""
    with opened_document(path) as doc:
        for obj in doc.Objects:
            if obj.isDerivedFrom("Mesh::Feature") and obj.Mesh.CountFacets:
                return "mesh", mesh_arrays(obj.Mesh)
        for obj in doc.Objects:
            shape = getattr(obj, "Shape", None)
            if shape is not None and not shape.isNull() and (shape.Solids or shape.Shells):
                return "brep", shape.copy()
        raise WireWBError("%s has no mesh, solid or shell to slice" % path)
