"""Read single wires (polylines in mm) from drawing and curve files; no FreeCAD.

Formats: SVG (every path and basic shape, with its transforms, via
svgelements; curves sampled at a given spacing; y flipped so the drawing
reads as on screen), CSV (x, y[, z] rows, optional header), JSON (a list of
points, {"points": [...], "closed": bool} or the contours written by
`wirewb slice`), OBJ (``l`` polylines, or the vertex order when there are
none; ``*controls*.obj`` files are closed uniform cubic B-spline control
points, as in Fabricable 3D Wire Art, and are sampled), Quick, Draw! ndjson (each stroke a wire) and Hershey .jhf fonts
(each pen stroke of a glyph a wire).  A file whose last point repeats its
first gives a closed wire.  Every reader returns a list of Wire.
"""
import csv
import json
import os
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass

import numpy as np

from .. import limits
from ..errors import WireWBError
from ..fileio import read_json as read_json_file, read_text
from . import polyline

SVG_SPACING_MM = 2.0        # sampling step along SVG curves
BSPLINE_SAMPLES_PER_SPAN = 4


@dataclass
class Wire:
    points: np.ndarray      # (n, 3) in mm
    closed: bool
    name: str = ""

    def length(self):
        return polyline.length(self.points, self.closed)


def _wire(points, name, closed=None):
    points = limits.check_coordinates(points, name)
    limits.check_count(len(points), limits.MAX_POINTS, "points", name)
    if points.ndim == 2 and points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    if closed is None:
        closed = len(points) > 2 and np.allclose(points[0], points[-1], rtol=0, atol=1e-9)
    if closed and len(points) > 1 and np.allclose(points[0], points[-1], rtol=0, atol=1e-9):
        points = points[:-1]
    return Wire(points, bool(closed), name)


# ------------------------------------------------------------------ SVG

def read_svg(path, spacing=SVG_SPACING_MM, scale=1.0):
    """The wires of an SVG, scaled by ``scale`` before the curves are sampled
    every ``spacing`` mm (so the samples lie on the true scaled curve)."""
    import svgelements
    check_svg_size(path)
    try:
        document = svgelements.SVG.parse(path, ppi=25.4)   # 1 user unit of a mm-sized page = 1 mm
    except (OSError, ValueError, SyntaxError) as exc:
        raise WireWBError("cannot read SVG %s: %s" % (path, exc)) from None
    except Exception as exc:   # the XML parser's own ParseError
        raise WireWBError("%s is not a readable SVG file: %s" % (path, exc)) from None
    subpaths, budget = [], [limits.MAX_POINTS]
    try:   # every subpath planned (bounds checked) before any is sampled
        for number, element in enumerate(document.elements()):
            if not isinstance(element, svgelements.Shape):
                continue
            path_element = element if isinstance(element, svgelements.Path) else svgelements.Path(element)
            if scale != 1.0:   # before flattening: chords are then measured against the scaled curve
                path_element = path_element * svgelements.Matrix.scale(scale)
                path_element.reify()
            for sub_number, subpath in enumerate(path_element.as_subpaths()):
                name = "%s#%d.%d" % (element.id or "path", number, sub_number)
                subpaths.append((_curve_pieces(list(subpath), spacing, name, budget), name))
        wires = [wire for wire in (_sample_subpath(*planned) for planned in subpaths) if wire is not None]
    except WireWBError as exc:
        raise WireWBError("%s %s" % (path, exc)) from None
    if not wires:
        raise WireWBError("%s has no path or shape to bend (an SVG needs at least one <path>, "
                          "<polyline>, <line>, <rect>, <circle> or <ellipse> with length)" % path)
    return wires


def check_svg_size(path):
    """Refuse an SVG nested deeper than MAX_NESTING or whose <use> copies expand past
    MAX_SVG_ELEMENTS, before svgelements expands it (recursively, copying every use)."""
    children, linked, ids, open_elements = [], [], {}, []
    try:
        for event, element in ElementTree.iterparse(path, events=("start", "end")):
            if event == "end":
                open_elements.pop()
                element.clear()
                continue
            index = len(children)
            children.append([])
            if open_elements:
                children[open_elements[-1]].append(index)
            open_elements.append(index)
            if len(open_elements) > limits.MAX_NESTING:
                raise WireWBError("%s nests elements more than %d deep; flatten its groups"
                                  % (path, limits.MAX_NESTING))
            if element.get("id"):
                ids[element.get("id")] = index
            link = element.get("href") or element.get("{http://www.w3.org/1999/xlink}href") or ""
            linked.append(link[1:] if element.tag.rsplit("}", 1)[-1] == "use" and link.startswith("#") else None)
    except ElementTree.ParseError as exc:
        raise WireWBError("%s is not a readable SVG file: %s" % (path, exc)) from None
    except OSError as exc:
        raise WireWBError("cannot read SVG %s: %s" % (path, exc.strerror)) from None
    if children and _expanded_size(children, [ids.get(k) for k in linked], path) > limits.MAX_SVG_ELEMENTS:
        raise WireWBError("%s expands to more than %d elements once its <use> copies are made"
                          % (path, limits.MAX_SVG_ELEMENTS))


def _expanded_size(children, used, path):
    """Elements under the root (index 0) with every <use> replaced by what it refers to;
    counted without recursion, saturating just past the limit."""
    cap = limits.MAX_SVG_ELEMENTS + 1
    size, pending, on_path = [None] * len(children), [0], set()
    while pending:
        k = pending[-1]
        if size[k] is not None:
            pending.pop()
            continue
        parts = children[k] + ([used[k]] if used[k] is not None else [])
        missing = [p for p in parts if size[p] is None]
        if not missing:
            size[k] = min(cap, 1 + sum(size[p] for p in parts))
            pending.pop()
            on_path.discard(k)
        elif k in on_path:
            raise WireWBError("%s: a <use> refers to an element that contains it" % path)
        else:
            on_path.add(k)
            pending.extend(missing)
    return size[0]


def _curve_pieces(segments, spacing, name, budget):
    """(segment, samples) for the segments of a subpath, samples None for straight ones;
    the bounds (coordinates, wire length, budget of points) are checked before any sampling."""
    import svgelements
    pieces, length = [], 0.0
    for segment in segments:
        if segment.end is None or (segment.start is None and not isinstance(segment, svgelements.Move)):
            continue
        limits.check_coordinates([(p.x, p.y) for p in segment if p is not None], name)
        if isinstance(segment, (svgelements.Move, svgelements.Line, svgelements.Close)):
            pieces.append((segment, None))
            continue
        length += segment.length(error=1e-6)   # mm; the default 1e-12 takes seconds on long curves
        limits.check_length(length, name)
        count = max(2, int(np.ceil(segment.length(error=1e-6) / spacing)))
        budget[0] -= count
        if budget[0] < 0:
            raise WireWBError("%s: sampling the drawing every %g mm makes more than %d points"
                              % (name, spacing, limits.MAX_POINTS))
        pieces.append((segment, count))
    return pieces


def _sample_subpath(planned, name):
    """The wire of one subpath from its (segment, samples) of _curve_pieces."""
    import svgelements
    points, closed = [], False
    for segment, pieces in planned:
        if isinstance(segment, svgelements.Close):
            closed = True
        if pieces is None:
            points.append((segment.end.x, segment.end.y))
        else:
            points.extend((p.x, p.y) for p in (segment.point(t) for t in np.linspace(0, 1, pieces + 1)[1:]))
    xy = np.array([(x, -y) for x, y in points], dtype=float)   # SVG y points down
    if len(xy) < 2:
        return None
    keep = np.r_[True, np.linalg.norm(np.diff(xy, axis=0), axis=1) > 1e-9]
    xy = xy[keep]          # sampling artefacts (a Move onto the previous end, a zero Close)
    if len(xy) < 2:
        return None
    return _wire(xy, name, closed or None)   # None: closed when it returns to its start


# ------------------------------------------------------- CSV, JSON, OBJ

def read_csv(path):
    rows = []
    for number, row in enumerate(csv.reader(read_text(path).splitlines()), 1):
        cells = [c.strip() for c in row if c.strip()]
        if not cells or cells[0].startswith("#"):
            continue
        try:
            values = [float(c) for c in cells]
        except ValueError:
            if not rows:
                continue          # a header line
            raise WireWBError("%s line %d: expected numbers x, y[, z], got %r"
                              % (path, number, row)) from None
        if len(values) not in (2, 3):
            raise WireWBError("%s line %d: expected 2 or 3 coordinates, got %d"
                              % (path, number, len(values)))
        rows.append(values + [0.0] * (3 - len(values)))
        limits.check_count(len(rows), limits.MAX_POINTS, "points", path)   # as they come: small memory
    if not rows:
        raise WireWBError("%s holds no points (expected rows x, y[, z])" % path)
    return [_wire(rows, os.path.basename(path))]


def read_json(path):
    """A polyline (a list of points, or {"points": [...], "closed": bool}), or
    the contours of `wirewb slice` ({"contours": [{"id", "closed", "points"}]})."""
    data = read_json_file(path)
    name = os.path.basename(path)
    if isinstance(data, dict) and isinstance(data.get("contours"), list):
        if not data["contours"]:
            raise WireWBError("%s holds no contours" % path)
        return [_json_wire(c, "%s contour %s" % (name, c.get("id", k) if isinstance(c, dict) else k))
                for k, c in enumerate(data["contours"])]
    return [_json_wire(data, name)]


def _json_wire(data, name):
    closed = None
    if isinstance(data, dict):
        closed = data.get("closed")
        data = data.get("points")
        if closed is not None and not isinstance(closed, bool):
            raise WireWBError("%s: \"closed\" must be true or false, got %r" % (name, closed))
    if not isinstance(data, list) or not data:
        raise WireWBError("%s: expected a list of points or {\"points\": [...], \"closed\": ...}"
                          % name)
    try:
        points = np.array(data, dtype=float)
    except (TypeError, ValueError):
        raise WireWBError("%s: every point must be [x, y] or [x, y, z] numbers" % name) from None
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise WireWBError("%s: every point must be [x, y] or [x, y, z]" % name)
    return _wire(points, name, closed)


def closed_bspline_samples(controls, per_span=BSPLINE_SAMPLES_PER_SPAN):
    """Points of the closed uniform cubic B-spline with these control points."""
    t = np.arange(per_span) / per_span
    basis = np.stack([(1 - t) ** 3, 3 * t ** 3 - 6 * t ** 2 + 4, -3 * t ** 3 + 3 * t ** 2 + 3 * t + 1,
                      t ** 3], axis=1) / 6.0
    count = len(controls)
    index = (np.arange(count)[:, None] + np.arange(4)[None, :]) % count
    return np.einsum("sk,ckd->csd", basis, controls[index]).reshape(-1, 3)


def read_obj(path, bspline_controls=None):
    """OBJ wire; ``bspline_controls`` None decides by the file name (*controls*)."""
    vertices, polylines = [], []
    for number, line in enumerate(read_text(path).splitlines(), 1):
        parts = line.split()
        if not parts:
            continue
        try:
            if parts[0] == "v":
                vertices.append([float(v) for v in parts[1:4]])
                if len(vertices[-1]) != 3:
                    raise ValueError("a vertex needs x y z")
            elif parts[0] == "l":
                polylines.append([int(v.split("/")[0]) for v in parts[1:]])
                if 0 in polylines[-1]:
                    raise ValueError("OBJ numbers vertices from 1")
        except ValueError as exc:
            raise WireWBError("%s line %d: malformed %r (%s)" % (path, number, line[:80].strip(), exc)) from None
    if not vertices:
        raise WireWBError("%s has no vertices" % path)
    vertices = np.array(vertices)
    name = os.path.basename(path)
    if bspline_controls is None:
        bspline_controls = "controls" in name
    if bspline_controls:
        return [_wire(closed_bspline_samples(vertices), name, closed=True)]
    if not polylines:
        return [_wire(vertices, name)]
    return [_wire(vertices[chain], name) for chain in _join_polylines(polylines, len(vertices), path)]


def _join_polylines(polylines, count, path):
    """Vertex chains (0-based) of the curves an OBJ's ``l`` elements draw;
    a closed chain repeats its first vertex at the end."""
    neighbours = {}
    for poly in polylines:
        for a, b in zip(poly, poly[1:]):
            a, b = (a - 1 if a > 0 else count + a), (b - 1 if b > 0 else count + b)
            if not (0 <= a < count and 0 <= b < count):
                raise WireWBError("%s: a line element uses vertex %d, but the file has %d vertices"
                                  % (path, (a if not 0 <= a < count else b) + 1, count))
            if a != b:
                neighbours.setdefault(a, set()).add(b)
                neighbours.setdefault(b, set()).add(a)
    branch = [v for v, ns in neighbours.items() if len(ns) > 2]
    if branch:
        raise WireWBError("%s is branched at vertex %d (%d edges meet there): a bent wire is one "
                          "curve; split the file into single curves" % (path, branch[0] + 1,
                                                                       len(neighbours[branch[0]])))
    seen, chains = set(), []
    ends = sorted(v for v, ns in neighbours.items() if len(ns) == 1)
    for start in ends + sorted(neighbours):
        if start in seen:
            continue
        chain, previous = [start], None
        seen.add(start)
        while True:
            step = [v for v in neighbours[chain[-1]] if v != previous and (v not in seen or
                                                                       (v == start and len(chain) > 2))]
            if not step:
                break
            previous = chain[-1]
            chain.append(step[0])
            if step[0] == start:
                break
            seen.add(step[0])
        chains.append(chain)
    return chains


# -------------------------------------------------- Quick, Draw! and Hershey

def _without_repeats(points):
    """Drop consecutive repeated samples (a resting pen in a sketch stroke)."""
    points = np.asarray(points, dtype=float)
    return points[np.r_[True, np.any(np.diff(points, axis=0) != 0, axis=1)]]


def read_quickdraw(path, drawing=0):
    """The strokes of one drawing of a Quick, Draw! ndjson file, one wire each
    (repeated pen samples dropped)."""
    lines = [line for line in read_text(path).splitlines() if line.strip()]
    if not 0 <= drawing < len(lines):
        raise WireWBError("%s has %d drawings; drawing %d does not exist" % (path, len(lines), drawing))
    try:
        strokes = json.loads(lines[drawing])["drawing"]
        return [_wire(_without_repeats(np.column_stack([stroke[0], -np.asarray(stroke[1], dtype=float)])),
                      "%s#%d.%d" % (os.path.basename(path), drawing, k))
                for k, stroke in enumerate(strokes)]
    except (ValueError, KeyError, TypeError, IndexError, RecursionError) as exc:
        raise WireWBError("%s drawing %d is not a Quick, Draw! record: %s" % (path, drawing, exc)) from None


def read_hershey(path, glyph):
    """The pen strokes of one glyph (by its position in the .jhf file, or a
    character of an ASCII-ordered font starting at space) as wires."""
    glyphs = []
    text = read_text(path).splitlines()
    row = 0
    while row < len(text):
        line = text[row]
        if not line.strip():
            row += 1
            continue
        count = int(line[5:8])
        body = line[8:]
        while len(body) < 2 * count and row + 1 < len(text):   # long glyphs wrap
            row += 1
            body += text[row]
        glyphs.append(body[:2 * count])
        row += 1
    index = ord(glyph) - 32 if isinstance(glyph, str) else glyph
    if not 0 <= index < len(glyphs):
        raise WireWBError("%s has %d glyphs; glyph %r does not exist" % (path, len(glyphs), glyph))
    body, strokes, current = glyphs[index], [], []
    for k in range(2, len(body), 2):          # the first pair is the glyph's margins
        pair = body[k:k + 2]
        if pair == " R":
            strokes.append(current)
            current = []
        else:
            current.append((ord(pair[0]) - ord("R"), -(ord(pair[1]) - ord("R"))))
    strokes.append(current)
    return [_wire(s, "%s#%r.%d" % (os.path.basename(path), glyph, k))
            for k, s in enumerate(strokes) if len(s) >= 2]


READERS = {".svg": read_svg, ".csv": read_csv, ".json": read_json, ".obj": read_obj,
           ".ndjson": read_quickdraw}


def read_wires(path, scale=1.0):
    """All wires of a file, by its extension (not .FCStd: see cad.wires),
    scaled by ``scale`` (an SVG before its curves are sampled)."""
    extension = os.path.splitext(path)[1].lower()
    if not os.path.isfile(path):
        raise WireWBError("no such file: %s" % path)
    if extension not in READERS:
        raise WireWBError("cannot read wires from %s: use SVG, CSV, JSON, OBJ, ndjson or FCStd"
                          % path)
    if extension == ".svg":
        return read_svg(path, scale=scale)
    return [scaled(wire, scale) for wire in READERS[extension](path)]


def scaled(wire, factor):
    return Wire(wire.points * factor, wire.closed, wire.name)


def resampled(wire, count):
    """The wire with ``count`` points evenly spaced along it (Table 1 sizes)."""
    ring = np.vstack([wire.points, wire.points[:1]]) if wire.closed else wire.points
    along = polyline.arc_lengths(ring)
    targets = np.linspace(0.0, along[-1], count + (1 if wire.closed else 0))
    if wire.closed:
        targets = targets[:-1]
    points = np.column_stack([np.interp(targets, along, ring[:, k]) for k in range(3)])
    return Wire(points, wire.closed, wire.name)
