"""A wire's rest shape as the bender and the builder need it (Miguel et al. 2016, section 5.1).

- ``bend_program``: feed, bend, feed, ... built directly from the rest polyline
  (every vertex is a bend point; the angle is the signed rest turning angle,
  positive to the left as ``bend_program.replay`` turns).  The program holds
  the wire's angles; the exporters add the machine profile's springback
  compensation (the linear fit of ``wirewb calibrate springback``, inverted as
  in section 5.1).  Checked against the machine: feeds at least its minimum
  feed, bends at most its largest bend.
- ``svg`` and ``dxf``: 1:1 drawings (mm) of the rest polyline with the bend
  points numbered in bending order from the start (the cut), the start and
  end marked, and the target shape dashed for comparison.
"""
import io
import math

import numpy as np

from ..errors import WireWBError
from .bend_program import BendProgram, Step
from .single_bend import compensate
from .fabricable import fabricable

LENGTH_ROUNDING_MM = 1e-6


def bend_program(rest, machine, material, name=""):
    """BendProgram of a RestShape (rest.lengths mm, rest.rest_turns rad)."""
    steps, shortest = [], fabricable(machine).min_line_mm
    for index, length in enumerate(rest.lengths):
        if length < shortest - LENGTH_ROUNDING_MM:
            raise WireWBError("%s: edge %d is %.3f mm, below the %.1f mm machine '%s' feeds between bends "
                              "(its minimum feed and the pin's distance)"
                              % (name or "wire", index, length, shortest, machine.name))
        steps.append(Step("feed", length=float(length)))
        if index < len(rest.rest_turns):
            angle = math.degrees(float(rest.rest_turns[index]))
            if abs(compensate(angle, machine)) > machine.max_bend_deg + 1e-9:
                raise WireWBError("%s: bend %d of %.1f deg needs %.1f deg with springback, beyond machine "
                                  "'%s' limit %.1f deg" % (name or "wire", index + 1, angle,
                                                           compensate(angle, machine), machine.name,
                                                           machine.max_bend_deg))
            steps.append(Step("bend", angle=angle))
    steps.append(Step("cut"))
    return BendProgram(steps=steps, material=material.name, diameter=material.diameter_mm,
                       machine=machine.name, name=name)


def _bounds(*point_sets, margin):
    points = np.vstack(point_sets)
    low, high = points.min(axis=0) - margin, points.max(axis=0) + margin
    return low, high


def svg(rest, title, diameter_mm):
    """SVG text of the rest shape at 1:1 (mm), bend points numbered, target dashed."""
    margin = 10.0 + 2 * diameter_mm
    low, high = _bounds(rest.rest, rest.target, margin=margin)
    width, height = high - low

    def xy(point):                      # SVG's y points down
        return "%.3f,%.3f" % (point[0] - low[0], high[1] - point[1])

    label = max(3.0, 1.5 * diameter_mm)
    parts = ['<?xml version="1.0" encoding="UTF-8"?>',
             '<svg xmlns="http://www.w3.org/2000/svg" width="%.3fmm" height="%.3fmm" '
             'viewBox="0 0 %.3f %.3f">' % (width, height, width, height),
             "<title>%s</title>" % title,
             '<polyline points="%s" fill="none" stroke="#999999" stroke-width="0.5" '
             'stroke-dasharray="3,2"/>' % " ".join(xy(p) for p in rest.target),
             '<polyline points="%s" fill="none" stroke="#000000" stroke-width="%.3f" '
             'stroke-linejoin="round"/>' % (" ".join(xy(p) for p in rest.rest), diameter_mm)]
    for number, point in enumerate(rest.rest[1:-1], start=1):
        x, y = xy(point).split(",")
        parts.append('<circle cx="%s" cy="%s" r="%.2f" fill="#d00000"/>' % (x, y, 0.5 * diameter_mm))
        parts.append('<text x="%.3f" y="%.3f" font-size="%.2f" font-family="sans-serif" '
                     'fill="#d00000">%d</text>' % (float(x) + diameter_mm, float(y) - diameter_mm,
                                                   label, number))
    for name, point in (("start", rest.rest[0]), ("end", rest.rest[-1])):
        x, y = xy(point).split(",")
        parts.append('<text x="%s" y="%.3f" font-size="%.2f" font-family="sans-serif" '
                     'fill="#0050c0">%s</text>' % (x, float(y) + 2 * label, label, name))
    parts.append('<text x="2" y="%.2f" font-size="%.2f" font-family="sans-serif">%s, 1:1 mm</text>'
                 % (label + 1, label, title))
    parts.append("</svg>")
    return "\n".join(parts) + "\n"


def dxf(rest, title, diameter_mm):
    """DXF text (ezdxf, mm) of the rest shape: layers REST, TARGET, BENDS."""
    import ezdxf
    doc = ezdxf.new("R2010")
    doc.units = ezdxf.units.MM
    for layer, colour in (("REST", 7), ("TARGET", 8), ("BENDS", 1)):
        doc.layers.add(layer, color=colour)
    space = doc.modelspace()
    space.add_lwpolyline([tuple(p) for p in rest.rest], dxfattribs={"layer": "REST"})
    space.add_lwpolyline([tuple(p) for p in rest.target], dxfattribs={"layer": "TARGET"})
    height = max(3.0, 1.5 * diameter_mm)
    for number, point in enumerate(rest.rest[1:-1], start=1):
        space.add_circle(tuple(point), 0.5 * diameter_mm, dxfattribs={"layer": "BENDS"})
        space.add_text(str(number), dxfattribs={"layer": "BENDS", "height": height,
                                                "insert": (point[0] + diameter_mm, point[1] + diameter_mm)})
    low = rest.rest.min(axis=0)
    space.add_text(title, dxfattribs={"layer": "REST", "height": height,
                                      "insert": (low[0], low[1] - 3 * height)})
    stream = io.StringIO()
    doc.write(stream)
    return stream.getvalue()
