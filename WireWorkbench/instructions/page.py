"""A printed page as plain data: lines, circles and texts in millimetres on the paper.

The origin is the paper's lower left corner, x to the right, y up.  Every renderer
draws these items at exactly these coordinates, so a length on the page is a length
on paper (the 1:1 templates rely on it).
"""
from dataclasses import dataclass, field

import numpy as np

from ..errors import WireWBError

PAPERS = {"a4": (210.0, 297.0), "letter": (215.9, 279.4)}   # portrait, mm
MARGIN_MM = 12.0           # inside every printer's unprintable border
PT_MM = 25.4 / 72.0        # one typographic point in mm
CHAR_WIDTH_EM = 0.62       # upper bound of DejaVu Sans' average advance, for fitting texts


class InstructionsCancelled(WireWBError):
    """The user stopped the layout or the rendering."""


def report_progress(progress, fraction, message):
    if progress is not None and progress(fraction, message) is False:
        raise InstructionsCancelled("instructions cancelled: nothing was written")


def paper_size(name):
    try:
        return PAPERS[name.lower()]
    except (KeyError, AttributeError):
        raise WireWBError("--paper must be one of %s, got %r" % (", ".join(PAPERS), name)) from None


@dataclass
class Line:
    points: np.ndarray          # (n, 2) mm
    width: float = 0.3          # mm
    color: str = "#000000"
    dash: tuple = ()            # (on, off) mm; empty: solid
    closed: bool = False
    cap: str = "round"          # round, or butt: ends flush (a halo under a redrawn piece)


@dataclass
class Circle:
    centre: tuple
    radius: float
    edge: str = "#000000"
    fill: str = "none"
    width: float = 0.3


@dataclass
class Text:
    x: float
    y: float
    text: str
    size: float = 9.0           # pt
    align: str = "left"         # left, center, right
    valign: str = "baseline"    # baseline, center, top
    bold: bool = False
    color: str = "#000000"


def text_width(text, size_pt):
    """An upper bound of the printed width of a single-line text, mm."""
    return len(text) * size_pt * PT_MM * CHAR_WIDTH_EM


@dataclass
class Page:
    width: float
    height: float
    title: str = ""
    kind: str = ""              # cover, step, template, table, point, summary
    items: list = field(default_factory=list)

    def add(self, item):
        self.items.append(item)
        return item

    def line(self, points, **style):
        return self.add(Line(np.asarray(points, dtype=float), **style))

    def text(self, x, y, text, **style):
        return self.add(Text(x, y, text, **style))

    def circle(self, centre, radius, **style):
        return self.add(Circle(tuple(centre), radius, **style))


def clip_polyline(points, box):
    """The pieces of a polyline inside box = (xmin, ymin, xmax, ymax), by Liang-Barsky per segment."""
    xmin, ymin, xmax, ymax = box
    pieces, current = [], []
    for a, b in zip(points[:-1], points[1:]):
        d = b - a
        t0, t1 = 0.0, 1.0
        inside = True
        for p, q in ((-d[0], a[0] - xmin), (d[0], xmax - a[0]), (-d[1], a[1] - ymin), (d[1], ymax - a[1])):
            if abs(p) < 1e-12:
                if q < 0:
                    inside = False
                    break
                continue
            t = q / p
            if p < 0:
                t0 = max(t0, t)
            else:
                t1 = min(t1, t)
        if not inside or t0 > t1:
            if len(current) > 1:
                pieces.append(np.array(current))
            current = []
            continue
        start, end = a + t0 * d, a + t1 * d
        if not current or np.linalg.norm(current[-1] - start) > 1e-9:
            if len(current) > 1:
                pieces.append(np.array(current))
            current = [start]
        current.append(end)
        if t1 < 1.0:
            pieces.append(np.array(current))
            current = []
    if len(current) > 1:
        pieces.append(np.array(current))
    return pieces


def fit_transform(points, box, pad=0.0):
    """(scale, offset) mapping 2D points uniformly into box = (xmin, ymin, xmax, ymax), centred."""
    points = np.asarray(points, dtype=float)
    low, high = points.min(axis=0), points.max(axis=0)
    size = np.maximum(high - low, 1e-9)
    room = np.array([box[2] - box[0] - 2 * pad, box[3] - box[1] - 2 * pad])
    scale = float(min(room / size))
    centre_box = np.array([(box[0] + box[2]) / 2, (box[1] + box[3]) / 2])
    offset = centre_box - scale * (low + high) / 2
    return scale, offset
