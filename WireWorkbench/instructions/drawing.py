"""Pieces shared by the booklet's pages: wire views, tables, headers, footers, scale bars."""
import numpy as np

from . import views
from .page import MARGIN_MM, PT_MM, fit_transform, text_width

STEP_COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
               "#17becf", "#bcbd22", "#7f7f7f"]
HIGHLIGHT = "#d62728"
PLACED = "#8a8a8a"
TITLE_PT, BODY_PT, SMALL_PT = 15.0, 9.0, 7.0
LINE_GAP = 1.45     # line pitch in units of the font size
GAP_MM = 1.3        # clear paper on each side of the wire on top, where a wire passes below
GAP_STEP_MM = 0.25


def line_pitch(size_pt):
    return LINE_GAP * size_pt * PT_MM


def header(page, title, subtitle_lines=()):
    """Title and subtitle lines at the top margin; returns the y below them (mm)."""
    y = page.height - MARGIN_MM - TITLE_PT * PT_MM
    page.text(MARGIN_MM, y, title, size=TITLE_PT, bold=True)
    y -= line_pitch(TITLE_PT) * 0.9
    for line in subtitle_lines:
        for piece in wrap(line, page.width - 2 * MARGIN_MM, BODY_PT):
            page.text(MARGIN_MM, y, piece, size=BODY_PT)
            y -= line_pitch(BODY_PT)
    return y - 2.0


def wrap(text, width_mm, size_pt):
    """Greedy word wrap to lines no wider than width_mm."""
    lines, current = [], ""
    for word in text.split():
        trial = (current + " " + word).strip()
        if current and text_width(trial, size_pt) > width_mm:
            lines.append(current)
            current = word
        else:
            current = trial
    return lines + ([current] if current else [])


def footers(pages, name):
    """'name: page i of n' at the bottom margin of every page, once the count is known."""
    for number, page in enumerate(pages, start=1):
        page.text(page.width / 2, MARGIN_MM, "%s  -  page %d of %d" % (name, number, len(pages)),
                  size=SMALL_PT, align="center", color="#555555")


def table(page, top, columns, rows, size=BODY_PT, x=MARGIN_MM, bottom=None):
    """Rows of texts under a bold header row, columns = [(title, width_mm, align)].

    Draws from y=top down and stops above `bottom`; returns (y below, rows not drawn).
    """
    pitch = line_pitch(size)
    bottom = MARGIN_MM + 8.0 if bottom is None else bottom
    y = top - size * PT_MM

    def draw(values, bold):
        left = x
        for (title, width, align), value in zip(columns, values):
            anchor = {"left": left, "right": left + width - 1.5, "center": left + width / 2}[align]
            page.text(anchor, y, str(value), size=size, align=align, bold=bold)
            left += width
    draw([c[0] for c in columns], True)
    total = sum(c[1] for c in columns)
    page.line([[x, y - 0.35 * pitch], [x + total, y - 0.35 * pitch]], width=0.25)
    y -= pitch
    for count, row in enumerate(rows):
        if y < bottom:
            return y, rows[count:]
        draw(row, False)
        y -= pitch
    return y, []


def scale_bar(page, x, y, length_mm=100.0):
    """A bar of true length with a tick every 10 mm, and what it is for; returns its top y."""
    page.line([[x, y], [x + length_mm, y]], width=0.5)
    for k in range(int(length_mm // 10) + 1):
        tick = 2.5 if k % 5 == 0 else 1.5
        page.line([[x + 10 * k, y], [x + 10 * k, y + tick]], width=0.3)
    page.text(x + length_mm + 3, y, "%g mm: check the print scale on this bar (1:1)" % length_mm,
              size=SMALL_PT)
    return y + 3


def wire_view(page, box, wires, direction, styles, crossings=(), labels=None):
    """Draw 3D wires seen from `direction` fitted into box; returns the 2D map (points3d -> mm).

    wires: {id: (points (n, 3), closed)}; styles: {id: dict(width, color)}; crossings:
    [(point (3,), top_id, bottom_id, mark_label or None)]: the wire below is cut short on
    each side of the crossing, as in a knot diagram (real gaps, so every renderer shows them);
    labels: {id: text}.
    """
    everything = np.vstack([p for p, _ in wires.values()])
    scale, offset = fit_transform(views.project(everything, direction), box, pad=12.0)   # room for labels

    def to_page(points):
        return views.project(points, direction) * scale + offset
    gaps = {wire_id: [] for wire_id in wires}
    for point, top, bottom, _ in crossings:
        if top in wires and bottom in wires:
            gaps[bottom].append(to_page(np.atleast_2d(point))[0])
    gap = max(style["width"] for style in styles.values()) / 2 + GAP_MM
    for wire_id in sorted(wires, key=lambda i: styles[i]["width"]):   # the highlighted wire last
        points, closed = wires[wire_id]
        for piece, piece_closed in with_gaps(to_page(points), closed, gaps[wire_id], gap):
            page.line(piece, closed=piece_closed, **styles[wire_id])
    taken = []
    for point, _, _, mark in crossings:
        if mark:
            centre = to_page(np.atleast_2d(point))[0]
            page.circle(centre, 3.4, edge="#000000", width=0.35)
            _place_mark(page, centre, mark, box, taken)
    for wire_id, text in (labels or {}).items():
        drawn = to_page(wires[wire_id][0])
        centre = np.array([(box[0] + box[2]) / 2, (box[1] + box[3]) / 2])
        far = drawn[np.argmax(np.linalg.norm(drawn - centre, axis=1))]
        outward = (far - centre) / max(np.linalg.norm(far - centre), 1e-9)
        spot = far + 4.0 * outward
        align = "left" if outward[0] >= 0 else "right"
        width = text_width(text, BODY_PT)
        low_x, high_x = (box[0], box[2] - width) if align == "left" else (box[0] + width, box[2])
        spot = np.clip(spot, [low_x, box[1] + 2.0], [high_x, box[3] - 2.0])   # inside the box
        page.text(spot[0], spot[1], text, size=BODY_PT, bold=True, color=styles[wire_id]["color"],
                  align=align, valign="center")
    return to_page


def _place_mark(page, centre, mark, box, taken):
    """A crossing's label beside its circle, on the first side that stays in the box and
    clear of the labels placed before (else the first side in the box)."""
    width, height = text_width(mark, SMALL_PT), SMALL_PT * PT_MM
    x, y = centre
    # (text anchor x, baseline y, align, the label's left edge)
    sides = [(x + 4.0, y + 1.6, "left", x + 4.0), (x + 4.0, y - 1.6 - height, "left", x + 4.0),
             (x - 4.0, y + 1.6, "right", x - 4.0 - width), (x - 4.0, y - 1.6 - height, "right", x - 4.0 - width),
             (x, y + 4.0, "center", x - width / 2), (x, y - 4.0 - height, "center", x - width / 2)]
    fitting = []
    for anchor, baseline, align, left in sides:
        label = (left, baseline, left + width, baseline + height)
        if box[0] <= label[0] and label[2] <= box[2] and box[1] <= label[1] and label[3] <= box[3]:
            fitting.append((label, anchor, baseline, align))
    if not fitting:
        fitting = [((x, y, x, y), x + 4.0, y + 1.6, "left")]
    clear = [f for f in fitting if not any(_overlaps(f[0], t) for t in taken)]
    label, anchor, baseline, align = (clear or fitting)[0]
    taken.append(label)
    page.text(anchor, baseline, mark, size=SMALL_PT, bold=True, align=align)


def _overlaps(a, b):
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def with_gaps(points, closed, centres, radius):
    """[(piece, closed)] of a 2D polyline with everything within radius of the centres removed."""
    if not centres:
        return [(points, closed)]
    path = np.vstack([points, points[:1]]) if closed else points
    dense = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):   # about GAP_STEP_MM apart, so a gap is that exact
        count = max(1, int(np.ceil(np.linalg.norm(b - a) / GAP_STEP_MM)))
        dense.append(a + np.outer(np.arange(1, count + 1) / count, b - a))
    dense = np.vstack(dense)
    distance = np.min([np.linalg.norm(dense - c, axis=1) for c in centres], axis=0)
    keep = distance > radius
    runs, start = [], None
    for index, kept in enumerate(keep):
        if kept and start is None:
            start = index
        elif not kept and start is not None:
            runs.append(dense[start:index])
            start = None
    if start is not None:
        runs.append(dense[start:])
    if closed and len(runs) > 1 and keep[0] and keep[-1]:   # the loop's seam is no gap
        runs = [np.vstack([runs[-1], runs[0][1:]])] + runs[1:-1]
    return [(run, False) for run in runs if len(run) > 1]
