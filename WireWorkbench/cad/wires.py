"""FreeCAD wires <-> the plain polylines and fitted segments of tuneit.

- ``shape_polyline(shape)``: the one wire of a Part shape (edges, a wire, a
  sketch's or a Draft wire's shape) as points in mm, edges discretized;
- ``document_polyline(path)``: the same for the one wire of an .FCStd file,
  leaving the file as it was;
- ``fitted_wire(segments)``: a Part wire of line and arc edges from the
  segments of tuneit.fitting.fit_wire, for the fitted-wire document object.
"""

import numpy as np

from ..errors import WireWBError
from .freecad_env import import_freecad
from .shapes import opened_document, scaled_shape

DEFLECTION_MM = 0.02   # chordal tolerance when discretizing curved edges (well below epsilon)


def _part():
    import_freecad()
    import Part
    return Part


def shape_polyline(shape, deflection=DEFLECTION_MM, where="the shape"):
    """(points (n, 3), closed) of the single wire of a shape."""
    Part = _part()
    if shape is None or shape.isNull() or not shape.Edges:
        raise WireWBError("%s has no edges to make a wire from" % where)
    if shape.Faces:
        raise WireWBError("%s has faces: select the edges, a wire or a sketch to fit, not a "
                          "solid or surface" % where)
    wires = shape.Wires if shape.Wires else []
    if not wires:
        sorted_edges = Part.__sortEdges__(shape.Edges)
        wires = [Part.Wire(sorted_edges)]
    if len(wires) != 1:
        raise WireWBError("%s holds %d separate wires; a bent wire is one curve: fit them one at "
                          "a time" % (where, len(wires)))
    wire = wires[0]
    points = np.array([[v.x, v.y, v.z] for v in wire.discretize(Deflection=deflection)])
    closed = bool(wire.isClosed())
    if closed and len(points) > 1 and np.allclose(points[0], points[-1], atol=1e-9):
        points = points[:-1]
    keep = np.r_[True, np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-9]
    return points[keep], closed   # discretizing puts each shared vertex once per edge


def document_polyline(path, deflection=DEFLECTION_MM, scale=1.0):
    """(points, closed, label) of the one wire-like object of a FreeCAD document, scaled about
    the origin by ``scale`` before it is discretized (so the points lie within ``deflection``
    of the true scaled curve, as an SVG's are).

    Wire-like: a shape with edges and no faces (Part wires and edges, Draft
    wires and B-splines, Sketcher sketches).  The document is closed again
    unchanged.
    """
    with opened_document(path) as doc:
        found = []
        for obj in doc.Objects:
            shape = getattr(obj, "Shape", None)
            if shape is not None and not shape.isNull() and shape.Edges and not shape.Faces:
                found.append(obj)
        # an object another one is built from (a sketch under a Draft wire, say) is not a second wire
        used = {o.Name for obj in found for o in obj.OutList}
        found = [obj for obj in found if obj.Name not in used]
        if not found:
            raise WireWBError("%s has no wire, sketch or edges to fit" % path)
        if len(found) > 1:
            raise WireWBError("%s has %d wires (%s); keep the one to bend in its own document"
                              % (path, len(found), ", ".join(o.Label for o in found)))
        points, closed = shape_polyline(scaled_shape("brep", found[0].Shape, scale), deflection,
                                        "object '%s' of %s" % (found[0].Label, path))
        return points, closed, found[0].Label


def _vector(values):
    FreeCAD = import_freecad()
    return FreeCAD.Vector(*[float(v) for v in values])


def fitted_wire(segments):
    """A Part.Wire of the fitted chain: a line edge per line, a circle arc per arc."""
    Part = _part()
    edges = []
    for seg in segments:
        if seg.kind == "line":
            edges.append(Part.LineSegment(_vector(seg.start), _vector(seg.end)).toShape())
        else:
            edges.append(Part.Arc(_vector(seg.start), _vector(seg.midpoint()),
                                  _vector(seg.end)).toShape())
    if not edges:
        raise WireWBError("the fitted chain is empty")
    return Part.Wire(edges)

