"""The human-bending sheet of a tuned wire (Tune-It, Wu et al. 2024, section 5): the machine
bends the tuned points to machine_angle so that the rest of the wire stays clear of it, and a
person bends each of them, in order, to target_angle.

Per tuned point: its distance from the wire's start, the angle to bend to and which way, the
wire around the point before and after, and a 1:1 angle template to lay the wire on instead
of a goniometer.  Angles follow DESIGN.md: with the wire's start to the left, a positive
bend turns the wire left, counter-clockwise as printed.
"""
import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import WireWBError
from ..fabrication.bend_program import replay
from ..geometry.polyline import arc_lengths
from .drawing import BODY_PT, HIGHLIGHT, PLACED, SMALL_PT, footers, header, table
from .page import MARGIN_MM, Page, fit_transform, paper_size, report_progress

AROUND_MM = 80.0          # wire drawn on each side of the point in the before/after views
TEMPLATE_ARM_MM = 60.0    # arms of the 1:1 angle template


@dataclass
class TunedPoint:
    order: int             # from 1: the order a person bends them in
    step: int              # index of the bend in the program's steps
    s: float               # mm from the wire's start
    machine_angle: float   # degrees, what the machine made
    target_angle: float    # degrees, what to bend to


def tuned_points(report, program):
    """The tuned points of the tune report (or of the program's own "tuned"), in bending order."""
    raw = report.get("tuned_points") if isinstance(report, dict) else None
    if raw is None:
        raw = [{"step": t.step, "machine_angle": t.machine_angle, "target_angle": t.target_angle}
               for t in program.tuned]
    if not isinstance(raw, list):
        raise WireWBError("the tune report's \"tuned_points\" must be a list")
    points = []
    for k, item in enumerate(raw, start=1):
        try:
            step = int(item["step"])
            machine, target = float(item["machine_angle"]), float(item["target_angle"])
        except (KeyError, TypeError, ValueError):
            raise WireWBError("tuned point %d is malformed: %r (expected step, machine_angle, "
                              "target_angle)" % (k, item)) from None
        if not 0 <= step < len(program.steps) or program.steps[step].op != "bend":
            raise WireWBError("tuned point %d names step %d, which is not a bend of the program"
                              % (k, step))
        s = float(item["s"]) if item.get("s") is not None else distance_to_step(program, step)
        points.append(TunedPoint(int(item.get("order", k)), step, s, machine, target))
    if not points:
        raise WireWBError("this wire has no tuned points: the machine makes it as designed, "
                          "there is nothing to bend by hand")
    return sorted(points, key=lambda p: p.order)


def distance_to_step(program, index):
    return float(sum(s.length for s in program.steps[:index] if s.op in ("feed", "arc")))


def change_text(point):
    delta = point.target_angle - point.machine_angle
    way = "counter-clockwise" if delta > 0 else "clockwise"
    if point.machine_angle * point.target_angle < 0:
        sense = "through straight to the other side"
    elif abs(point.target_angle) > abs(point.machine_angle):
        sense = "further into the bend"
    else:
        sense = "opening the bend"
    return "%.1f deg %s as printed (%s)" % (abs(delta), way, sense)


def turn_text(angle):
    side = "left" if angle > 0 else "right" if angle < 0 else "straight"
    return "%+.1f deg (turns %s; inner angle %.1f deg)" % (angle, side, 180.0 - abs(angle))


def _with_angles(program, angles):
    steps = list(program.steps)
    for index, angle in angles.items():
        steps[index] = replace(steps[index], angle=angle)
    return replace(program, steps=steps)


def local_view(program, point_step, radius=AROUND_MM):
    """The wire within radius (arc length) of a bend, in its bend plane: the bend at the origin,
    the wire arriving along +x; returns (points (n, 2), index of the bend point)."""
    trace = replay(program)
    vertex = trace.vertices[point_step]
    heading, normal = trace.frames[point_step - 1] if point_step else (np.array([1.0, 0, 0]),
                                                                        np.array([0, 0, 1.0]))
    side = np.cross(normal, heading)
    arc = arc_lengths(trace.points)
    keep = np.abs(arc - arc[vertex]) <= radius
    local = trace.points[keep] - trace.points[vertex]
    return np.column_stack([local @ heading, local @ side]), int(np.argmax(np.flatnonzero(keep) == vertex))


def straight_beside(program, index):
    """Lengths (mm) of straight wire just before and just after a bend (rotations do not bend)."""
    def run(indices):
        total = 0.0
        for k in indices:
            step = program.steps[k]
            if step.op == "feed":
                total += step.length
            elif step.op != "rotate":
                break
        return total
    return run(range(index - 1, -1, -1)), run(range(index + 1, len(program.steps)))


def human_bending_pages(report, program, paper="a4", name="wire", progress=None):
    """The summary page, then one page per tuned point in bending order; progress as in
    booklet.assembly_pages."""
    width, height = paper_size(paper)
    points = tuned_points(report, program)
    pages = [summary_page(points, program, name, width, height)]
    done = {}
    for point in points:
        report_progress(progress, point.order / (len(points) + 1), "tuned point %d" % point.order)
        before = _with_angles(program, dict(done))
        done[point.step] = point.target_angle
        after = _with_angles(program, dict(done))
        pages.append(point_page(point, len(points), before, after, width, height))
    footers(pages, name + " (human bending)")
    return pages


def summary_page(points, program, name, width, height):
    page = Page(width, height, "human bending", "summary")
    y = header(page, "%s: human-bending sheet" % name, [
        "The machine made the wire with %d tuned point%s bent to a safe machine angle "
        "(Tune-It, section 5). Bend each back by hand, in this order, to its target angle." % (
            len(points), "" if len(points) == 1 else "s"),
        "Material %s, %.1f mm; the wire is %.1f mm long. Distances are measured along the wire "
        "from its start (the end the machine fed first)." % (
            program.material or "as designed", program.diameter, program.total_length()),
        "Lay the wire with its start to the left: + angles turn left (counter-clockwise as "
        "printed). One page per point follows, with a 1:1 angle template."])
    columns = [("order", 12, "right"), ("from start mm", 24, "right"), ("machine deg", 22, "right"),
               ("bend to deg", 22, "right"), ("   change", 100, "left")]
    rows = [[p.order, "%.1f" % p.s, "%+.1f" % p.machine_angle, "%+.1f" % p.target_angle,
             "   " + change_text(p)] for p in points]
    table(page, y - 2, columns, rows, size=SMALL_PT + 0.5)   # the longest change text fits A4
    return page


def point_page(point, count, before, after, width, height):
    page = Page(width, height, "tuned point %d" % point.order, "point")
    y = header(page, "Tuned point %d of %d: %.1f mm from the start" % (point.order, count, point.s), [
        "Bend to %s." % turn_text(point.target_angle),
        "The machine made %s: bend %s." % (turn_text(point.machine_angle), change_text(point)),
        "Hold the wire on the left arm of the template at the red dot (%.1f mm from the start) "
        "and bend the right part until it lies on the solid red arm." % point.s])
    half = (width - 2 * MARGIN_MM - 6) / 2
    panel_top, panel_bottom = y - 4, y - 4 - 78
    panels = [("before (as the machine made it)", before), ("after (bent to %+.1f deg)" % point.target_angle, after)]
    drawn = [local_view(program, point.step) for _, program in panels]
    everything = np.vstack([p for p, _ in drawn])
    scale, _ = fit_transform(everything, (0, 0, half, panel_top - panel_bottom - 10), pad=4)
    for k, ((title, _), (points2d, at)) in enumerate(zip(panels, drawn)):
        left = MARGIN_MM + k * (half + 6)
        box = (left, panel_bottom, left + half, panel_top - 8)
        _, offset = fit_transform(everything * scale, box, pad=4)
        placed = points2d * scale + offset
        page.text(left, panel_top - 3, title, size=BODY_PT, bold=True)
        page.line([[box[0], box[1]], [box[2], box[1]], [box[2], box[3]], [box[0], box[3]]],
                  closed=True, width=0.15, color="#bbbbbb")
        page.line(placed[:at + 1], width=0.6, color=PLACED)
        page.line(placed[at:], width=0.8, color=HIGHLIGHT if k else "#000000")
        page.circle(placed[at], 1.3, edge=HIGHLIGHT, fill=HIGHLIGHT, width=0.2)
    page.text(MARGIN_MM, panel_bottom - 4, "Drawn at %.2f : 1 in the bend plane at the point; grey: "
              "the wire before it (from the start), %g mm each side." % (scale, AROUND_MM), size=SMALL_PT,
              color="#555555")
    angle_template(page, point, straight_beside(after, point.step),
                   (MARGIN_MM, MARGIN_MM + 8, width - MARGIN_MM, panel_bottom - 10))
    return page


def angle_template(page, point, straights, box):
    """1:1: the arriving arm, the arm at the target angle (solid red) and at the machine's (dashed)."""
    centre = np.array([(box[0] + box[2]) / 2 + 10, (box[1] + box[3]) / 2])
    arm = min(TEMPLATE_ARM_MM, (box[3] - box[1]) / 2 - 8, (box[2] - box[0]) / 2 - 20)
    page.text(box[0], box[3] - 2, "1:1 angle template", size=BODY_PT, bold=True)
    before_len, after_len = (min(arm, s) if s > 0 else arm for s in straights)

    def ray(angle, length):
        a = math.radians(angle)
        return centre + length * np.array([math.cos(a), math.sin(a)])
    page.line([centre - [arm, 0], centre], width=0.25, color="#000000", dash=(1.5, 1.0))
    page.line([centre - [before_len, 0], centre], width=0.9, color="#000000")
    page.line([centre, ray(point.machine_angle, arm)], width=0.35, color=PLACED, dash=(2.0, 1.2))
    page.line([centre, ray(point.target_angle, arm)], width=0.25, color=HIGHLIGHT, dash=(1.5, 1.0))
    page.line([centre, ray(point.target_angle, after_len)], width=0.9, color=HIGHLIGHT)
    page.circle(centre, 1.4, edge=HIGHLIGHT, fill=HIGHLIGHT, width=0.2)
    for degrees in range(-180, 181, 5):   # protractor ticks around the bend
        inner = arm * (0.86 if degrees % 15 else 0.80)
        page.line([ray(degrees, inner), ray(degrees, arm * 0.9)], width=0.15, color="#999999")
    low, high = sorted((0.0, point.target_angle))
    sweep = np.radians(np.linspace(low, high, 40))
    radius = arm * 0.45
    page.line(centre + radius * np.column_stack([np.cos(sweep), np.sin(sweep)]), width=0.3,
              color=HIGHLIGHT)
    middle = point.target_angle / 2 if abs(point.target_angle) >= 40 else (
        point.target_angle + math.copysign(22.0, point.target_angle or 1.0))
    label = ray(middle, radius + 6)
    page.text(label[0], label[1], "%+.1f deg" % point.target_angle, size=BODY_PT, bold=True,
              color=HIGHLIGHT, align="center", valign="center")
    machine_label = ray(point.machine_angle, arm + 4)
    page.text(machine_label[0], machine_label[1], "machine %+.1f" % point.machine_angle, size=SMALL_PT,
              color="#555555", align="left" if math.cos(math.radians(point.machine_angle)) >= 0 else "right",
              valign="center")
    start = centre - [arm, 0]
    page.text(start[0] - 2, start[1], "to the start", size=SMALL_PT, align="right", valign="center")
