"""Pages to a PDF through matplotlib's PDF backend: real (TrueType) text, vector lines, and an
exact scale: each figure is the paper's size in inches and one axes spans it with limits in
mm, so one data unit is one millimetre on paper."""
import io

import numpy as np

from ..fileio import write_atomically
from .page import Circle, Line, PT_MM, Text, report_progress

MM_PT = 1.0 / PT_MM


def pdf_bytes(pages, title="", progress=None):
    """The PDF of the pages; progress(fraction, message) as in booklet.assembly_pages."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    from matplotlib import pyplot as plt
    from matplotlib.backends.backend_pdf import PdfPages
    buffer = io.BytesIO()
    settings = {"pdf.fonttype": 42, "path.simplify": False, "font.family": "DejaVu Sans"}
    with matplotlib.rc_context(settings), PdfPages(buffer, metadata={"Title": title, "Creator": "WireWorkbench"}) as pdf:
        for number, page in enumerate(pages):
            report_progress(progress, number / len(pages), "page %d of %d" % (number + 1, len(pages)))
            figure = plt.figure(figsize=(page.width / 25.4, page.height / 25.4))
            axes = figure.add_axes([0, 0, 1, 1])
            axes.set_xlim(0, page.width)
            axes.set_ylim(0, page.height)
            axes.set_axis_off()
            axes.set_autoscale_on(False)
            for item in page.items:
                _draw(axes, item)
            pdf.savefig(figure)
            plt.close(figure)
    return buffer.getvalue()


def _draw(axes, item):
    from matplotlib.patches import Circle as CirclePatch
    if isinstance(item, Line):
        points = np.vstack([item.points, item.points[:1]]) if item.closed else item.points
        # matplotlib scales dash lengths by the line width
        style = {"linestyle": (0, tuple(d / item.width for d in item.dash))} if item.dash else {}
        axes.plot(points[:, 0], points[:, 1], color=item.color, linewidth=item.width * MM_PT,
                  solid_capstyle=item.cap, solid_joinstyle="round", clip_on=False, **style)
    elif isinstance(item, Circle):
        axes.add_artist(CirclePatch(item.centre, item.radius, edgecolor=item.edge,
                                   facecolor=item.fill if item.fill != "none" else "none",
                                   linewidth=item.width * MM_PT, clip_on=False))
    elif isinstance(item, Text):
        axes.text(item.x, item.y, item.text, fontsize=item.size, ha=item.align,
                  va={"baseline": "baseline", "center": "center", "top": "top"}[item.valign],
                  fontweight="bold" if item.bold else "normal", color=item.color, clip_on=False)


def write_pdf(pages, path, title="", progress=None):
    write_atomically(path, pdf_bytes(pages, title, progress))
