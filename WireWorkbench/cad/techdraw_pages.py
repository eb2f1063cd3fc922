"""Instruction pages as TechDraw pages: a DrawPage per page, on a WireWorkbench template of the
paper's size (frame and an editable title), holding the page as one 1:1 symbol view whose
SVG is render_svg's drawing of the same Page the PDF prints.  TechDraw edits, exports and
prints them like any drawing."""
import os

from ..instructions.page import MARGIN_MM
from ..instructions.render_svg import FREECAD_NS, page_svg
from .freecad_env import headless_qt_application

FRAME_MM = MARGIN_MM - 4.0


def template_svg(width, height):
    """A blank template with a frame inside the margin and one editable field for the title."""
    return ('<svg xmlns="http://www.w3.org/2000/svg" xmlns:freecad="%s" width="%gmm" height="%gmm" '
            'viewBox="0 0 %g %g">\n'
            '<rect x="%g" y="%g" width="%g" height="%g" fill="none" stroke="#000000" stroke-width="0.25"/>\n'
            '<text x="%g" y="%g" font-family="DejaVu Sans" font-size="2.5" text-anchor="end" '
            'freecad:editable="Title"><tspan>WireWorkbench instructions</tspan></text>\n</svg>\n'
            % (FREECAD_NS, width, height, width, height, FRAME_MM, FRAME_MM, width - 2 * FRAME_MM,
               height - 2 * FRAME_MM, width - FRAME_MM - 2.0, FRAME_MM + 3.0))


def add_pages(doc, pages, group_name, title):
    """Add the pages to doc in a group named group_name (an earlier one is replaced).

    Returns the group.  The caller recomputes and saves.
    """
    headless_qt_application()
    old = doc.getObject(group_name)
    if old is not None:
        for obj in old.OutList:   # the pages, their templates and views
            for child in obj.OutList:
                doc.removeObject(child.Name)
            doc.removeObject(obj.Name)
        doc.removeObject(old.Name)
    group = doc.addObject("App::DocumentObjectGroup", group_name)
    group.Label = title
    for number, page in enumerate(pages, start=1):
        drawing = doc.addObject("TechDraw::DrawPage", "InstructionPage")
        drawing.Label = "%s %d: %s" % (title, number, page.title)
        template = doc.addObject("TechDraw::DrawSVGTemplate", "InstructionTemplate")
        path = os.path.join(doc.TransientDir, "wirewb-template-%gx%g.svg" % (page.width, page.height))
        if not os.path.exists(path):
            with open(path, "w", encoding="utf-8") as handle:
                handle.write(template_svg(page.width, page.height))
        template.Template = path
        drawing.Template = template
        sheet = doc.addObject("TechDraw::DrawViewSymbol", "InstructionSheet")
        sheet.Label = "%s %d content" % (title, number)
        sheet.Symbol = page_svg(page)
        drawing.addView(sheet)
        sheet.ScaleType = "Custom"
        sheet.Scale = 1.0
        sheet.X, sheet.Y = page.width / 2, page.height / 2
        group.addObject(drawing)
    return group
