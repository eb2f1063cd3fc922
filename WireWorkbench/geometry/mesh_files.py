"""Mesh files checked before FreeCAD reads them, and meshes made comparable across formats.

FreeCAD's readers hang on some malformed files (an OFF header followed by
words, a binary PLY whose counts exceed the file) and silently drop bad
faces of others.  check_mesh_file reads the header, the counts and every
face index of OFF, OBJ, STL and PLY files and raises a WireWBError naming
the first problem; it imports no FreeCAD.  merge_coincident_vertices gives
every format the shared vertices an STL gets from FreeCAD, so a mesh whose
faces each have their own vertices slices into the same closed loops.
"""
import os
import re
import struct

import numpy as np

from ..errors import WireWBError
from ..fileio import read_text
from .. import limits
from . import polyline

MAX_MESH_ELEMENTS = 20_000_000    # vertices or faces of a mesh file (a large 3D scan has a few million)
PLY_TYPES = {"char": "b", "int8": "b", "uchar": "B", "uint8": "B", "short": "h", "int16": "h",
             "ushort": "H", "uint16": "H", "int": "i", "int32": "i", "uint": "I", "uint32": "I",
             "float": "f", "float32": "f", "double": "d", "float64": "d"}


def _lines(path, kinds=None):
    """(line number, tokens) of the non-empty lines of a text mesh file, comments left out;
    kinds: only the lines whose first token is one of these."""
    found = []
    for number, line in enumerate(read_text(path).splitlines(), 1):
        if kinds is not None and line.lstrip()[:1] not in kinds:
            continue
        tokens = (line.split("#", 1)[0] if "#" in line else line).split()
        if tokens and (kinds is None or tokens[0] in kinds):
            found.append((number, tokens))
    return found


def _int(token, where):
    try:
        return int(token)
    except ValueError:
        raise WireWBError("%s: expected a whole number, got %r" % (where, token[:40])) from None


def _floats(tokens, where):
    try:
        return [float(t) for t in tokens]
    except ValueError:
        raise WireWBError("%s: expected numbers, got %r" % (where, " ".join(tokens)[:60])) from None


def _check_count(count, what, where):
    if count < 0 or count > MAX_MESH_ELEMENTS:
        raise WireWBError("%s: %d %s is not a possible count (0 to %d)" % (where, count, what, MAX_MESH_ELEMENTS))


def _check_faces(faces, vertex_count, path, first=0):
    """faces: [(where, [0-based indices])]; first: the number of the first vertex in the file."""
    if not faces:
        raise WireWBError("%s is not a mesh: it has no faces" % path)
    for where, indices in faces:
        if len(indices) < 3:
            raise WireWBError("%s %s: a face needs at least 3 vertices, got %d" % (path, where, len(indices)))
        bad = [i for i in indices if not 0 <= i < vertex_count]
        if bad:
            raise WireWBError("%s %s: vertex index %d is out of range (the file has %d vertices)"
                              % (path, where, bad[0] + first, vertex_count))


def check_off(path):
    lines = _lines(path)
    if not lines or not re.fullmatch(r"(ST)?C?N?4?n?OFF", lines[0][1][0]):
        raise WireWBError("%s is not an OFF file: it must start with OFF" % path)
    tokens = lines[0][1][1:]
    rest = lines[1:]
    if not tokens:   # the counts on the next line
        if not rest:
            raise WireWBError("%s: no vertex and face counts after OFF" % path)
        (number, tokens), rest = rest[0], rest[1:]
    where = "%s line %d" % (path, lines[0][0] if lines[0][1][1:] else number)
    if len(tokens) < 2:
        raise WireWBError("%s: expected vertex, face and edge counts" % where)
    vertex_count, face_count = _int(tokens[0], where), _int(tokens[1], where)
    _check_count(vertex_count, "vertices", where)
    _check_count(face_count, "faces", where)
    if len(rest) < vertex_count + face_count:
        raise WireWBError("%s: the header promises %d vertices and %d faces but %d lines follow"
                          % (where, vertex_count, face_count, len(rest)))
    vertices = []
    for number, tokens in rest[:vertex_count]:
        if len(tokens) < 3:
            raise WireWBError("%s line %d: a vertex needs x y z" % (path, number))
        vertices.append(_floats(tokens[:3], "%s line %d" % (path, number)))
    limits.check_coordinates(vertices, path)
    faces = []
    for number, tokens in rest[vertex_count:vertex_count + face_count]:
        where = "%s line %d" % (path, number)
        size = _int(tokens[0], where)
        if len(tokens) < size + 1:
            raise WireWBError("%s: a face of %d vertices lists %d" % (where, size, len(tokens) - 1))
        faces.append(("line %d" % number, [_int(t, where) for t in tokens[1:size + 1]]))
    _check_faces(faces, vertex_count, path)


def check_obj(path):
    vertices, faces = [], []
    for number, tokens in _lines(path, ("v", "f")):
        if tokens[0] == "v":
            if len(tokens) < 4:
                raise WireWBError("%s line %d: a vertex needs x y z" % (path, number))
            vertices.append(_floats(tokens[1:4], "%s line %d" % (path, number)))
        elif tokens[0] == "f":
            where = "%s line %d" % (path, number)
            vertex_count = len(vertices)
            indices = [_int(t.split("/")[0], where) for t in tokens[1:]]
            if 0 in indices:
                raise WireWBError("%s: vertex index 0 does not exist (OBJ numbers vertices from 1)" % where)
            # negative indices count back from the last vertex read so far
            faces.append(("line %d" % number, [i - 1 if i > 0 else vertex_count + i for i in indices]))
    _check_count(len(vertices), "vertices", path)
    limits.check_coordinates(vertices, path)
    _check_faces(faces, len(vertices), path, first=1)


def check_stl(path):
    size = os.path.getsize(path)
    with open(path, "rb") as handle:
        head = handle.read(84)
    if head[:5].lower() == b"solid" and not (size >= 84 and 84 + 50 * struct.unpack("<I", head[80:84])[0] == size):
        text = read_text(path)
        vertices = re.findall(r"^\s*vertex\s+(.*)$", text, re.MULTILINE)
        facets = len(re.findall(r"^\s*facet\b", text, re.MULTILINE))
        if not facets:
            raise WireWBError("%s is not a mesh: it has no 'facet normal ...' block of an ASCII STL" % path)
        if len(vertices) != 3 * facets:
            raise WireWBError("%s: %d facets need %d vertex lines, the file has %d"
                              % (path, facets, 3 * facets, len(vertices)))
        for k, line in enumerate(vertices):
            values = _floats(line.split(), "%s vertex %d" % (path, k + 1))
            if len(values) != 3:
                raise WireWBError("%s vertex %d: expected x y z" % (path, k + 1))
            limits.check_coordinates(values, "%s vertex %d" % (path, k + 1))
        return
    if size < 84:
        raise WireWBError("%s is too short for a binary STL (%d bytes; the header alone is 84)" % (path, size))
    count = struct.unpack("<I", head[80:84])[0]
    if count == 0 or 84 + 50 * count > size:
        raise WireWBError("%s: the binary STL header promises %d triangles (%d bytes) but the file "
                          "has %d bytes" % (path, count, 84 + 50 * count, size))
    if count > MAX_MESH_ELEMENTS:
        _check_count(count, "triangles", path)
    data = np.fromfile(path, dtype=np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)),
                                             ("attribute", "<u2")]), count=count, offset=84)
    limits.check_coordinates(data["corners"], path)


def _ply_header(path):
    with open(path, "rb") as handle:
        head = handle.read(65536)
    end = head.find(b"end_header")
    if not head.startswith(b"ply") or end < 0:
        raise WireWBError("%s is not a PLY file: it must start with 'ply' and end its header with "
                          "'end_header'" % path)
    body_start = head.index(b"\n", end) + 1 if b"\n" in head[end:] else len(head)
    try:
        lines = [line.split() for line in head[:end].decode("ascii").splitlines()]
    except UnicodeDecodeError:
        raise WireWBError("%s: the PLY header is not text" % path) from None
    form, elements = None, []
    for number, tokens in enumerate(lines, 1):
        where = "%s header line %d" % (path, number)
        if not tokens or tokens[0] in ("ply", "comment", "obj_info"):
            continue
        if tokens[0] == "format" and len(tokens) >= 2:
            form = tokens[1]
        elif tokens[0] == "element" and len(tokens) == 3:
            count = _int(tokens[2], where)
            _check_count(count, tokens[1], where)
            elements.append((tokens[1], count, []))
        elif tokens[0] == "property" and elements and len(tokens) >= 3:
            kinds = tokens[2:-1] if tokens[1] == "list" else tokens[1:-1]
            if len(kinds) != (2 if tokens[1] == "list" else 1) or any(k not in PLY_TYPES for k in kinds):
                raise WireWBError("%s: unknown property type in %r" % (where, " ".join(tokens)))
            elements[-1][2].append((tokens[-1], kinds, tokens[1] == "list"))
        else:
            raise WireWBError("%s: cannot read %r" % (where, " ".join(tokens)[:60]))
    if form not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise WireWBError("%s: unknown PLY format %r" % (path, form))
    return form, elements, body_start


class _AsciiBody:
    """The records of an ASCII PLY body, one line each."""

    def __init__(self, path, data):
        self.path = path
        try:
            self.rows = iter([line.split() for line in data.decode("ascii").splitlines() if line.strip()])
        except UnicodeDecodeError:
            raise WireWBError("%s: an ASCII PLY body must be text" % path) from None

    def records(self, name, count, properties):
        for record in range(count):
            row = next(self.rows, None)
            if row is None:
                raise WireWBError("%s: the body ends after %d of %d %s" % (self.path, record, count, name))
            values, row = {}, iter(row)
            for prop, _, is_list in properties:
                length = _int(next(row, "none"), "%s %s %d" % (self.path, name, record)) if is_list else 1
                values[prop] = [next(row, None) for _ in range(length)]
                if None in values[prop]:
                    raise WireWBError("%s: %s %d has too few values" % (self.path, name, record))
            yield record, values


class _BinaryBody:
    """The records of a binary PLY body; elements without lists are skipped by their size."""

    def __init__(self, path, data, order):
        self.path, self.data, self.order, self.offset = path, data, order, 0

    def _take(self, kind):
        size = struct.calcsize(PLY_TYPES[kind])
        if self.offset + size > len(self.data):
            raise WireWBError("%s: the PLY body ends before the counts of its header" % self.path)
        self.offset += size
        return struct.unpack_from(self.order + PLY_TYPES[kind], self.data, self.offset - size)[0]

    def records(self, name, count, properties):
        if not any(is_list for _, _, is_list in properties):
            size = struct.calcsize(self.order + "".join(PLY_TYPES[kinds[0]] for _, kinds, _ in properties))
            if self.offset + count * size > len(self.data):
                raise WireWBError("%s: the header promises %d %s of %d bytes but the body has %d bytes left"
                                  % (self.path, count, name, size, len(self.data) - self.offset))
            self.offset += count * size
            return
        for record in range(count):
            yield record, {prop: [self._take(kinds[-1]) for _ in range(self._take(kinds[0]) if is_list else 1)]
                           for prop, kinds, is_list in properties}


def check_ply(path):
    form, elements, body_start = _ply_header(path)
    counts = {name: count for name, count, _ in elements}
    if "vertex" not in counts:
        raise WireWBError("%s has no vertex element" % path)
    with open(path, "rb") as handle:
        handle.seek(body_start)
        data = handle.read()
    body = (_AsciiBody(path, data) if form == "ascii" else
            _BinaryBody(path, data, "<" if form == "binary_little_endian" else ">"))
    faces = []
    for name, count, properties in elements:
        for record, values in body.records(name, count, properties):
            indices = values.get("vertex_indices", values.get("vertex_index"))
            if name == "face" and indices is not None:
                faces.append(("face %d" % record, [_int(str(i), "%s face %d" % (path, record)) for i in indices]))
    _check_faces(faces, counts["vertex"], path)


BMS_MAGIC, BMS_VERSION = 0xA0B0C0D0, 0x010000
BMS_HEADER = 4 + 4 + 256 + 8      # magic, version, info text, point and facet counts


def check_bms(path):
    """FreeCAD's own binary mesh: header, counts against the size, and the facets' point indices."""
    size = os.path.getsize(path)
    with open(path, "rb") as handle:
        head = handle.read(BMS_HEADER)
    if len(head) < BMS_HEADER or struct.unpack("<II", head[:8]) != (BMS_MAGIC, BMS_VERSION):
        raise WireWBError("%s is not a FreeCAD binary mesh (.bms) of the current format" % path)
    points, facets = struct.unpack("<II", head[-8:])
    expected = BMS_HEADER + 12 * points + 24 * facets + 24   # xyz floats; 3 corners, 3 neighbours; box
    if size != expected:
        raise WireWBError("%s: the header promises %d points and %d facets (%d bytes) but the file has "
                          "%d bytes" % (path, points, facets, expected, size))
    if not facets:
        raise WireWBError("%s is not a mesh: it has no faces" % path)
    corners = np.fromfile(path, dtype="<u4", count=6 * facets, offset=BMS_HEADER + 12 * points).reshape(-1, 6)[:, :3]
    bad = np.flatnonzero(corners.max(axis=1) >= points)
    if len(bad):
        raise WireWBError("%s facet %d: vertex index %d is out of range (the file has %d vertices)"
                          % (path, bad[0], corners[bad[0]].max(), points))
    limits.check_coordinates(np.fromfile(path, dtype="<f4", count=3 * points, offset=BMS_HEADER), path)


CHECKS = {".off": check_off, ".obj": check_obj, ".stl": check_stl, ".ast": check_stl, ".ply": check_ply,
          ".bms": check_bms}


def check_mesh_file(path):
    """Raise WireWBError when a mesh file FreeCAD would read is malformed (formats in CHECKS)."""
    check = CHECKS.get(os.path.splitext(path)[1].lower())
    if check is not None:
        check(path)


def merge_coincident_vertices(points, triangles):
    """Points at the same position made one, in order of first use; triangles that lose a
    corner to the merge are dropped."""
    points = np.asarray(points, dtype=float) + 0.0      # -0.0 and 0.0 are one position
    _, first, inverse = np.unique(points, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    triangles = rank[inverse.reshape(-1)][np.asarray(triangles)]
    whole = (triangles[:, 0] != triangles[:, 1]) & (triangles[:, 1] != triangles[:, 2]) & \
        (triangles[:, 0] != triangles[:, 2])
    return points[first[order]], triangles[whole]


def without_repeated_triangles(triangles):
    """(triangles, count dropped): a triangle on the same three vertices as an earlier one
    (in any order) is dropped, as two copies of one shell give once their vertices merge."""
    triangles = np.asarray(triangles)
    corners = np.sort(triangles, axis=1)
    order = np.lexsort(corners.T[::-1])      # stable: of equal triangles the first comes first
    ranked = corners[order]
    repeated = np.zeros(len(triangles), dtype=bool)
    repeated[order[1:]] = (ranked[1:] == ranked[:-1]).all(axis=1)
    return triangles[~repeated], int(repeated.sum())


def coincident_loops(loops, tolerance):
    """Pairs (i, j) of loops (Loop: points, closed) that run along each other within tolerance,
    as two overlapping shells of a mesh give on one plane."""
    pairs = []
    lengths = [polyline.length(loop.points, loop.closed) for loop in loops]
    for i, a in enumerate(loops):
        for j in range(i + 1, len(loops)):
            b = loops[j]
            if abs(lengths[i] - lengths[j]) > tolerance * max(len(a.points), len(b.points)) or \
                    np.abs(a.points.min(axis=0) - b.points.min(axis=0)).max() > tolerance or \
                    np.abs(a.points.max(axis=0) - b.points.max(axis=0)).max() > tolerance:
                continue
            if _within(a, b, tolerance) and _within(b, a, tolerance):
                pairs.append((i, j))
    return pairs


def _within(a, b, tolerance, chunk=256):
    """Whether every vertex of loop a lies within tolerance of loop b (in chunks: small memory)."""
    return all(polyline.distance_to_polyline(a.points[k:k + chunk], b.points, b.closed).max() <= tolerance
               for k in range(0, len(a.points), chunk))
