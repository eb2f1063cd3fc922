"""The assembly booklet of a planar-rod design (Miguel et al. 2016, section 4.2 for the order
and the layering, 4.4 for the rest shapes when they exist): a cover with the finished
sculpture and the parts list, one page per assembly step, and the 1:1 bending templates.

Input is plain data: the planar report (assembly_order, crossings with their top wire,
material; later stages add "wires" with rest shapes), the layered contours of
structure.json and the bend programs per wire when they exist.
"""
from dataclasses import dataclass, field

import numpy as np

from ..errors import WireWBError
from ..geometry import polyline
from ..geometry.structure import Plane
from . import views
from .drawing import (BODY_PT, HIGHLIGHT, PLACED, SMALL_PT, STEP_COLORS, footers, header,
                      line_pitch, table, wire_view)
from .page import MARGIN_MM, Page, paper_size, report_progress
from .templates import template_pages, template_shape


@dataclass
class Part:
    """One wire of the sculpture."""
    id: int
    points: np.ndarray             # (n, 3) mm: the layered (target) wire
    closed: bool
    plane: Plane
    rest: np.ndarray = None        # (m, 2) mm: its rest shape, when the rest stage ran
    program: object = None         # BendProgram, when one exists
    info: dict = field(default_factory=dict)   # the report's "wires" entry

    @property
    def label(self):
        return "wire %d" % self.id

    def length(self):
        if "length" in self.info:
            return float(self.info["length"])
        if self.program is not None:
            return self.program.total_length()
        return polyline.length(self.points, self.closed)

    def cut_position(self):
        if not self.closed:
            text = "open wire: none"
        elif self.program is not None:   # the program opens the loop where its fit chose
            text = "where its program starts (template)"
        else:
            text = "at (%.0f, %.0f, %.0f)" % tuple(self.points[0])
        if "cut_gap" in self.info:
            text += ", gap %.1f mm" % float(self.info["cut_gap"])
        return text


@dataclass
class BookletData:
    name: str
    material: str
    order: list                     # wire ids in insertion order
    parts: dict                     # id -> Part
    crossings: list                 # dicts: contours, point, top (None: no contact), active
    stable: bool = True             # the layering's order stands step by step
    holds: object = None            # the wires as made: None (not judged) or the report's verdict

    def crossings_of_step(self, step):
        """(number from 1, crossing) of the crossings the step's wire makes with those placed."""
        new, placed = self.order[step - 1], set(self.order[:step - 1])
        return [(k, c) for k, c in enumerate(self.crossings, start=1)
                if new in c["contours"] and (set(c["contours"]) - {new}) <= placed
                and len(set(c["contours"])) == 2]


def booklet_data(report, structure_json, programs=None, name="design"):
    """BookletData from the planar report dict, structure.json dict and {wire id: BendProgram}."""
    programs = programs or {}
    try:
        contours = {int(c["id"]): c for c in structure_json["contours"]}
        order = [int(i) for i in (report.get("assembly_order") or report.get("partial_order") or [])]
        crossings = [{"contours": [int(i) for i in c["contours"]], "point": np.array(c["point"], float),
                      "top": None if c.get("top") is None else int(c["top"]),
                      "active": bool(c.get("active", True))} for c in report.get("crossings", [])]
        # numbered by wire pair, then position: the same numbers from a report or a document
        crossings.sort(key=lambda c: (sorted(c["contours"]), tuple(np.round(c["point"], 3))))
    except (KeyError, TypeError, ValueError) as exc:
        raise WireWBError("the planar report or structure is malformed (%s); run wirewb planar again"
                          % exc) from None
    if not order:
        raise WireWBError("the report has no assembly order: the layering found no stable step")
    missing = [i for i in order if i not in contours]
    if missing:
        raise WireWBError("the structure has no contour %s of the assembly order" % missing)
    wire_info = {int(w["id"]): w for w in report.get("wires", [])}
    parts = {}
    for wire_id in order:
        contour, info = contours[wire_id], wire_info.get(wire_id, {})
        points = np.array(info.get("target") or contour["points"], dtype=float)
        plane = Plane(contour["plane"]["origin"], contour["plane"]["normal"])
        rest = np.array(info["rest"], dtype=float) if info.get("rest") else None
        parts[wire_id] = Part(wire_id, points, bool(contour.get("closed", True)), plane, rest,
                              programs.get(wire_id), info)
    material = report.get("material", {})
    return BookletData(name, material.get("name", "") if isinstance(material, dict) else str(material),
                       order, parts, crossings, bool(report.get("layering_stable", report.get("stable", True))),
                       report.get("holds"))


def assembly_pages(data, paper="a4", progress=None):
    """Every page of the booklet, in order: cover, the steps, the templates.

    progress(fraction, message) is called before each part; when it returns False the
    layout stops with InstructionsCancelled.
    """
    width, height = paper_size(paper)
    parts = ([("cover", lambda: [cover_page(data, width, height)])]
             + [("step %d" % k, lambda k=k: [step_page(data, k, width, height)])
                for k in range(1, len(data.order) + 1)]
             + [("template of wire %d" % i, lambda i=i: template_pages(data.parts[i], width, height))
                for i in data.order])
    pages = []
    for number, (message, make) in enumerate(parts):
        report_progress(progress, number / len(parts), message)
        pages += make()
    footers(pages, data.name)
    return pages


def step_color(data, wire_id):
    return STEP_COLORS[data.order.index(wire_id) % len(STEP_COLORS)]


def _crossing_marks(crossings, labelled=()):
    """wire_view's (point, top, bottom, mark) of numbered crossings; no contact: no top, no gap."""
    marks = []
    for number, c in crossings:
        a, b = c["contours"]
        top = c["top"]
        bottom = None if top is None else (b if top == a else a)
        label = "C%d: %s" % (number, "free" if top is None else "%d on top" % top)
        marks.append((c["point"], top, bottom, label if number in labelled else None))
    return marks


def crossing_text(data, number, crossing):
    a, b = crossing["contours"]
    where = "at (%.0f, %.0f, %.0f)" % tuple(crossing["point"])
    if crossing["top"] is None:
        return "C%d: wire %d and wire %d %s: no contact force, either may lie on top" % (number, a, b, where)
    under = b if crossing["top"] == a else a
    return "C%d: wire %d and wire %d %s: wire %d on top of wire %d" % (
        number, a, b, where, crossing["top"], under)


def _holding_lines(holds):
    """What the planar report says of the wires as made (Miguel 4.4): hold or not, and why."""
    if not holds:
        return []
    if holds.get("stable"):
        return ["The wires as made hold the sculpture with their preload."]
    return ["Caution: the wires as made do not hold it: %s" % (holds.get("reasons") or ["see the report"])[0]]


def cover_page(data, width, height):
    page = Page(width, height, "cover", "cover")
    crossings_count = len(data.crossings)
    y = header(page, "%s: assembly instructions" % data.name, [
        "Planar-rod wire sculpture: %d wires, %d crossings, material %s." % (
            len(data.order), crossings_count, data.material or "as designed"),
        ("Every step of this order stands by itself (Miguel et al. 2016, 4.2)." if data.stable else
         "No fully stable order was found: the steps below are the largest stable part."),
        "Bend each wire on its 1:1 template (last pages), then insert them in the order of the "
        "steps, each crossing with the wire named on top."] + _holding_lines(data.holds))
    rows = [[part.label, data.order.index(i) + 1, "%.1f" % part.length(), _bend_count(part),
             part.cut_position()] for i, part in ((i, data.parts[i]) for i in data.order)]
    columns = [("wire", 24, "left"), ("step", 14, "right"), ("length mm", 24, "right"),
               ("bends", 16, "right"), ("cut position (mm)", 100, "left")]
    table_height = (len(rows) + 3) * line_pitch(BODY_PT)
    box = (MARGIN_MM, MARGIN_MM + 8 + table_height + 6, width - MARGIN_MM, y)
    wires = {i: (p.points, p.closed) for i, p in data.parts.items()}
    direction = views.best_direction(list(wires.values()), [])
    styles = {i: {"width": 0.7, "color": step_color(data, i)} for i in wires}
    all_crossings = [(k, c) for k, c in enumerate(data.crossings, start=1)]
    wire_view(page, box, wires, direction, styles, _crossing_marks(all_crossings),
              labels={i: p.label for i, p in data.parts.items()})
    page.text(MARGIN_MM, box[1] - 3, "Parts list (the finished sculpture above; colours by step)",
              size=BODY_PT, bold=True)
    y, _ = table(page, box[1] - 5, columns, rows)
    if any(str(row[3]).endswith("*") for row in rows):
        page.text(MARGIN_MM, y - 1, "* no bend program yet: the bends of the layered polyline's vertices",
                  size=SMALL_PT, color="#555555")
    return page


def _bend_count(part):
    if "bends" in part.info:
        return int(part.info["bends"])
    if part.program is not None:
        return sum(1 for s in part.program.steps if s.op in ("bend", "arc"))
    return "%d*" % len(template_shape(part).bends)


def step_page(data, step, width, height):
    wire_id = data.order[step - 1]
    part = data.parts[wire_id]
    page = Page(width, height, "step %d" % step, "step")
    crossings = data.crossings_of_step(step)
    lines = ["Insert %s (%.0f mm, %s), drawn thick in red; the wires already placed are grey." % (
        part.label, part.length(), "closed loop" if part.closed else "open")]
    if step == 1:
        lines.append("This is the first wire: hold it upright, in its plane as drawn.")
    if crossings:
        lines.append("Crossings of this step (circled):")
        lines += [crossing_text(data, number, c) for number, c in crossings]
    else:
        lines.append("This wire crosses none of the wires placed so far.")
    y = header(page, "Step %d of %d: %s" % (step, len(data.order), part.label), lines)
    placed = data.order[:step - 1]
    wires = {i: (data.parts[i].points, data.parts[i].closed) for i in placed + [wire_id]}
    direction = views.best_direction([wires[wire_id]], [wires[i] for i in placed])
    styles = {i: {"width": 0.45, "color": PLACED} for i in placed}
    styles[wire_id] = {"width": 1.1, "color": HIGHLIGHT}
    among = [(k, c) for k, c in enumerate(data.crossings, start=1)
             if set(c["contours"]) <= set(wires)]
    box = (MARGIN_MM, MARGIN_MM + 14, width - MARGIN_MM, y)
    wire_view(page, box, wires, direction, styles,
              _crossing_marks(among, labelled={n for n, _ in crossings}),
              labels={wire_id: part.label, **{i: data.parts[i].label for i in placed}})
    toward = views.view_basis(direction)[2]
    page.text(MARGIN_MM, MARGIN_MM + 8, "Seen from direction (%.2f, %.2f, %.2f), z up. A wire drawn "
              "broken at a crossing lies below the other." % tuple(toward), size=SMALL_PT, color="#555555")
    return page
