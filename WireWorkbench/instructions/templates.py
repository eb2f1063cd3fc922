"""1:1 bending templates: each wire's shape at true size, bend points numbered, a scale bar,
the bend table (feed before each bend and its angle), split over sheets with alignment
marks when the wire is larger than the page.

The shape drawn is, in order of preference: what the wire's bend program makes (its
replay, DESIGN.md's frame: a positive bend turns left, counter-clockwise as printed), the
rest shape of the rest stage (Miguel 4.4), or the layered wire in its own plane.
"""
import math
from dataclasses import dataclass

import numpy as np

from ..fabrication.bend_program import replay
from .drawing import BODY_PT, HIGHLIGHT, SMALL_PT, header, line_pitch, scale_bar, table, wrap
from .page import MARGIN_MM, Page, clip_polyline

OVERLAP_MM = 15.0          # sheets of a tiled template share this band
LABEL_PAD_MM = 7.0         # room around the shape for the bend numbers
BAR_MM = 100.0
TABLE_COLUMNS = [("#", 7, "right"), ("feed mm", 14, "right"), ("deg", 13, "right"),
                 ("arc mm", 13, "right"), ("at mm", 13, "right")]
TABLE_GROUP_MM = 61.0


@dataclass
class Bend:
    number: int
    point: np.ndarray      # (2,) mm in the template's frame
    feed: float            # mm fed since the previous bend
    angle: float           # degrees, positive turns left (counter-clockwise as printed)
    at: float              # mm from the wire's start
    arc_length: float = 0.0   # > 0: an arc of this length instead of a sharp bend


@dataclass
class TemplateShape:
    points: np.ndarray     # (n, 2) mm, open: a closed wire is drawn from its cut around to it
    bends: list
    tail: float            # mm fed after the last bend
    source: str            # what is drawn, said on the page


def plane_basis(normal):
    """(u, v) spanning a plane, u along the world x (or y) axis projected, v = n x u."""
    normal = np.asarray(normal, dtype=float)
    reference = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = reference - (reference @ normal) * normal
    u /= np.linalg.norm(u)
    return u, np.cross(normal, u)


def template_shape(part):
    if part.program is not None:
        return program_shape(part.program)
    if part.rest is not None:
        return polyline_shape(part.rest, False,
                              "the rest shape of %s (bends at its vertices)" % part.label)
    u, v = plane_basis(part.plane.normal)
    flat = np.column_stack([part.points @ u, part.points @ v])
    return polyline_shape(flat, part.closed,
                          "the layered wire in its plane, seen from the side of its normal; no rest "
                          "shape or bend program yet, so its bends are the polyline's vertices")


def program_shape(program):
    """The replayed program in its bend plane, bends where the program bends."""
    trace = replay(program)
    bends, fed, at, number = [], 0.0, 0.0, 0
    for index, step in enumerate(program.steps):
        if step.op == "feed":
            fed += step.length
            at += step.length
        elif step.op in ("bend", "arc"):
            number += 1
            start = trace.vertices[index - 1] if index else 0
            point = trace.points[trace.vertices[index] if step.op == "bend" else start, :2]
            bends.append(Bend(number, point, fed, step.angle, at,
                              step.length if step.op == "arc" else 0.0))
            at += step.length
            fed = 0.0
    three_d = any(s.op == "rotate" and abs(s.angle) > 1e-9 for s in program.steps)
    source = "the wire its bend program makes%s" % (
        " (3D: projected on its first bend plane)" if three_d else "")
    return TemplateShape(trace.points[:, :2], bends, fed, source)


def polyline_shape(points, closed, source):
    """Bends at every vertex that turns (a closed wire is cut at its first point)."""
    points = np.asarray(points, dtype=float)
    path = np.vstack([points, points[:1]]) if closed else points
    edges = np.diff(path, axis=0)
    lengths = np.linalg.norm(edges, axis=1)
    bends, at = [], 0.0
    for k in range(1, len(edges)):
        a, b = edges[k - 1], edges[k]
        angle = math.degrees(math.atan2(a[0] * b[1] - a[1] * b[0], a @ b))
        at += lengths[k - 1]
        if abs(angle) > 0.05:
            fed = at - (bends[-1].at if bends else 0.0)
            bends.append(Bend(len(bends) + 1, path[k], fed, angle, at))
    tail = lengths.sum() - (bends[-1].at if bends else 0.0)
    return TemplateShape(path, bends, float(tail), source)


def _rotated(shape, angle_rad):
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    rotation = np.array([[c, -s], [s, c]])
    points = shape.points @ rotation.T
    for bend in shape.bends:
        bend.point = rotation @ bend.point
    shape.points = points
    return shape


def _sheets(size, room):
    """Sheets needed along one axis for a drawing of `size` in windows of `room` overlapping."""
    return 1 if size <= room else int(math.ceil((size - OVERLAP_MM) / (room - OVERLAP_MM)))


def orient(shape, room):
    """Turn the drawing (any angle keeps it 1:1) to need the fewest sheets, then most spare room."""
    best = None
    for degrees in range(0, 180, 3):
        a = math.radians(degrees)
        c, s = math.cos(a), math.sin(a)
        p = shape.points @ np.array([[c, s], [-s, c]])
        size = np.ptp(p, axis=0) + 2 * LABEL_PAD_MM
        key = (_sheets(size[0], room[0]) * _sheets(size[1], room[1]), size[1], size[0])
        if best is None or key < best[0]:
            best = (key, a)
    return _rotated(shape, best[1])


def template_pages(part, width, height):
    shape = template_shape(part)
    top_lines = ["Lay the bent wire on the drawing: every bend point must fall on its circle. "
                 "Printed 1:1 (%s)." % shape.source]
    # one drawing box for every sheet, under the tallest header a sheet can have
    box_top = header(Page(width, height), "Template", top_lines + [_sheet_line(99, 99, 99, 99)]) - 2.0
    box = (MARGIN_MM, MARGIN_MM + 16.0, width - MARGIN_MM, box_top)
    room = (box[2] - box[0], box[3] - box[1])
    shape = orient(shape, room)
    low = shape.points.min(axis=0) - LABEL_PAD_MM
    size = shape.points.max(axis=0) + LABEL_PAD_MM - low
    columns, rows = _sheets(size[0], room[0]), _sheets(size[1], room[1])
    pages = []
    for row in range(rows):
        for column in range(columns):
            title = "Template: %s, 1:1" % part.label
            lines = list(top_lines)
            if rows * columns > 1:
                title += ", sheet %d of %d" % (len(pages) + 1, rows * columns)
                lines.append(_sheet_line(row + 1, column + 1, rows, columns))
            page = Page(width, height, title, "template")
            header(page, title, lines)
            window_low = low + np.array([column, rows - 1 - row]) * (np.array(room) - OVERLAP_MM)
            window = (window_low[0], window_low[1], window_low[0] + room[0], window_low[1] + room[1])
            used = _draw_sheet(page, shape, window, box, (columns, rows), low, size)
            scale_bar(page, MARGIN_MM, MARGIN_MM + 9.0, BAR_MM)
            pages.append(page)
    pages += _table_pages(part, shape, pages[0], used if rows * columns == 1 else None, width, height)
    return pages


def _sheet_line(row, column, rows, columns):
    return ("Sheet row %d, column %d of %d x %d: overlap the sheets %g mm so the numbered crosses "
            "coincide, then tape." % (row, column, rows, columns, OVERLAP_MM))


def _draw_sheet(page, shape, window, box, sheets, low, size):
    """Draw the part of the shape inside window at 1:1 into box; returns the lowest y used."""
    single = sheets == (1, 1)
    if single:   # a whole drawing sits at the top of the box, leaving room for the table below
        shift = np.array([box[0] + (box[2] - box[0] - size[0]) / 2, box[3] - size[1]]) - window[:2]
    else:
        shift = np.array(box[:2]) - np.array(window[:2])
    for piece in clip_polyline(shape.points, window):
        page.line(piece + shift, width=0.6, color="#000000")
    start = shape.points[0]
    if _inside(start, window):
        page.circle(start + shift, 1.6, edge=HIGHLIGHT, fill=HIGHLIGHT, width=0.2)
        page.text(*(start + shift + [2.5, -3.5]), "start", size=SMALL_PT, color=HIGHLIGHT, bold=True)
    for bend in shape.bends:
        if not _inside(bend.point, window):
            continue
        centre = bend.point + shift
        page.circle(centre, 1.2, edge=HIGHLIGHT, width=0.25)
        normal = _outward(shape, bend)
        spot = centre + 3.6 * normal
        page.text(spot[0], spot[1], str(bend.number), size=6.0, align="center", valign="center",
                  color=HIGHLIGHT)
    if not single:
        _alignment_marks(page, window, shift, sheets, size, low)
    return box[3] - size[1]


def _inside(point, window, pad=3.5):
    return (window[0] + pad <= point[0] <= window[2] - pad) and (window[1] + pad <= point[1] <= window[3] - pad)


def _outward(shape, bend):
    """Unit vector on the outer side of a bend (where its number goes)."""
    distances = np.linalg.norm(shape.points - bend.point, axis=1)
    k = int(np.argmin(distances))
    before = shape.points[max(k - 1, 0)]
    after = shape.points[min(k + 1, len(shape.points) - 1)]
    tangent = after - before
    if np.linalg.norm(tangent) < 1e-9:
        return np.array([0.0, 1.0])
    tangent /= np.linalg.norm(tangent)
    left = np.array([-tangent[1], tangent[0]])
    return -left if bend.angle > 0 else left


def _alignment_marks(page, window, shift, sheets, size, low):
    """Numbered crosses in every band two sheets share, at the same drawing coordinates on both."""
    columns, rows = sheets
    step = (window[2] - window[0] - OVERLAP_MM, window[3] - window[1] - OVERLAP_MM)
    xs = [low[0] + k * step[0] + OVERLAP_MM / 2 + (window[2] - window[0] - OVERLAP_MM)
          for k in range(columns - 1)]
    ys = [low[1] + k * step[1] + OVERLAP_MM / 2 + (window[3] - window[1] - OVERLAP_MM)
          for k in range(rows - 1)]
    marks = []
    for i, x in enumerate(xs):
        for y in np.arange(low[1] + 20.0, low[1] + size[1], 45.0):
            marks.append((x, y, "V%d" % (i + 1)))
    for j, y in enumerate(ys):
        for x in np.arange(low[0] + 20.0, low[0] + size[0], 45.0):
            marks.append((x, y, "H%d" % (j + 1)))
    for x, y, name in marks:
        if not _inside((x, y), window, pad=4.0):
            continue
        cx, cy = x + shift[0], y + shift[1]
        page.line([[cx - 3.5, cy], [cx + 3.5, cy]], width=0.25, color="#0055aa")
        page.line([[cx, cy - 3.5], [cx, cy + 3.5]], width=0.25, color="#0055aa")
        page.circle((cx, cy), 2.0, edge="#0055aa", width=0.2)
        page.text(cx + 2.6, cy + 2.6, name, size=5.5, color="#0055aa")


def bend_rows(shape):
    """Rows #, feed, angle, arc length (empty for a sharp bend), distance from the start."""
    rows = [[b.number, "%.1f" % b.feed, "%+.1f" % b.angle, "%.1f" % b.arc_length if b.arc_length else "",
             "%.1f" % b.at] for b in shape.bends]
    end = (shape.bends[-1].at + shape.bends[-1].arc_length) if shape.bends else 0.0
    rows.append(["end", "%.1f" % shape.tail, "cut", "", "%.1f" % (end + shape.tail)])
    return rows


def _table_pages(part, shape, first_page, used_y, width, height):
    """The bend table in columns of rows: under a single-sheet drawing if room, else on own pages."""
    rows = bend_rows(shape)
    intro = ("Bend table of %s: feed the length, then bend by the angle (+ turns left, "
             "counter-clockwise as printed; with an arc length, bend it gradually along that length). "
             "at: where the bend starts, from the wire's start." % part.label)
    pages = []
    page, top = None, None
    if used_y is not None and used_y - (MARGIN_MM + 22.0) > 6 * line_pitch(BODY_PT):
        page, top = first_page, used_y - 3.0
    while rows:
        if page is None:
            page = Page(width, height, "bend table %s" % part.label, "table")
            top = header(page, "Bend table: %s" % part.label, [])
            pages.append(page)
        for line in wrap(intro, width - 2 * MARGIN_MM, SMALL_PT):
            page.text(MARGIN_MM, top - 3.0, line, size=SMALL_PT)
            top -= line_pitch(SMALL_PT)
        for group in range(int((width - 2 * MARGIN_MM) // TABLE_GROUP_MM)):
            if not rows:
                break
            _, rows = table(page, top - 6.0, TABLE_COLUMNS, rows, size=SMALL_PT + 0.5,
                            x=MARGIN_MM + group * TABLE_GROUP_MM, bottom=MARGIN_MM + 22.0)
        page = None
    return pages
