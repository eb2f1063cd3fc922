"""Draw docs/images/fitting-split.png: an icon fitted by `wirewb fit`, split
at the corners the machine cannot bend, one colour per piece (one program
each).  Run: /usr/bin/python3 tools/split_figure.py [SVG] [SCALE]"""
import math
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
from WireWorkbench.cli.fit_cmd import fit_drawing, load_wires  # noqa: E402
from WireWorkbench.tuneit.fitting import bending_machine, unbendable_corners  # noqa: E402

EPS = 0.6

ICON = os.path.join(os.path.dirname(ROOT), "shared", "data", "curves", "2d", "lucide", "fish.svg")


def traced(seg):
    """Points along a fitted segment (arcs every 2 degrees)."""
    if seg.kind == "line":
        return np.array([seg.start, seg.end])
    inward = (seg.centre - seg.start) / seg.radius
    angles = np.linspace(0, math.radians(seg.sweep_deg), max(2, int(seg.sweep_deg / 2)))
    return seg.centre + seg.radius * (-np.cos(angles)[:, None] * inward
                                      + np.sin(angles)[:, None] * seg.tangent_in)


def main(path=ICON, scale=25.0):
    fitted, splits = fit_drawing(path, eps=EPS, scale=scale)
    figure, axes = plt.subplots(figsize=(8, 6))
    for points, closed, _ in load_wires(path, None, scale):
        ring = np.vstack([points, points[:1]]) if closed else points
        axes.plot(ring[:, 0], ring[:, 1], color="0.8", linewidth=6, solid_capstyle="round")
    colours = plt.cm.tab10(np.arange(len(fitted)) % 10)
    for colour, (_, piece, result) in zip(colours, fitted):
        for seg in result.segments:
            xy = traced(seg)
            axes.plot(xy[:, 0], xy[:, 1], color=colour, linewidth=2)
        axes.plot(*piece.points[0][:2], "o", color=colour, markersize=4)
    machine = bending_machine("tuneit-desktop")
    corners = [points[v] for points, closed, _ in load_wires(path, None, scale)
               for v, _ in unbendable_corners(points, closed, machine, EPS)]
    if corners:
        corners = np.array(corners)
        axes.plot(corners[:, 0], corners[:, 1], "x", color="red", markersize=10, mew=2)
    axes.set_aspect("equal")
    axes.set_axis_off()
    axes.set_title("%s x %g: %d pieces, %d split corners (red); grey: the drawing"
                   % (os.path.basename(path), scale, len(fitted), len(splits)))
    out = os.path.join(ROOT, "docs", "images", "fitting-split.png")
    figure.savefig(out, dpi=100, bbox_inches="tight")
    print("%s: %d pieces, splits: %s" % (out, len(fitted), "; ".join(m for _, m in splits)))


if __name__ == "__main__":
    main(*(sys.argv[1:2] or [ICON]), *map(float, sys.argv[2:3]))
