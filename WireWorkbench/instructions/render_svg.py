"""Pages as SVG, for TechDraw's symbol views: the same items at the same millimetres (the SVG
user unit is 1 mm, y flipped to SVG's downward axis).  Titles carry freecad:editable so an
engineer edits them in TechDraw."""
from xml.sax.saxutils import escape, quoteattr

from .drawing import TITLE_PT
from .page import PT_MM, Circle, Line, Text

FREECAD_NS = "http://www.freecadweb.org/wiki/index.php?title=Svg_Namespace"


def page_svg(page):
    height = page.height

    def xy(x, y):
        return "%.3f,%.3f" % (x, height - y)
    body = []
    for number, item in enumerate(page.items):
        if isinstance(item, Line):
            points = " ".join(xy(*p) for p in item.points)
            tag = "polygon" if item.closed else "polyline"
            dash = (' stroke-dasharray="%s"' % ",".join("%.3f" % d for d in item.dash)) if item.dash else ""
            body.append('<%s points="%s" fill="none" stroke="%s" stroke-width="%.3f" '
                        'stroke-linecap="%s" stroke-linejoin="round"%s/>'
                        % (tag, points, item.color, item.width, item.cap, dash))
        elif isinstance(item, Circle):
            x, y = item.centre
            body.append('<circle cx="%.3f" cy="%.3f" r="%.3f" fill="%s" stroke="%s" stroke-width="%.3f"/>'
                        % (x, height - y, item.radius, item.fill, item.edge, item.width))
        elif isinstance(item, Text):
            anchor = {"left": "start", "center": "middle", "right": "end"}[item.align]
            baseline = {"baseline": 0.0, "center": 0.35, "top": 0.8}[item.valign] * item.size * PT_MM
            editable = ' freecad:editable="text%d"' % number if item.size >= TITLE_PT else ""
            body.append('<text x="%.3f" y="%.3f" font-family="DejaVu Sans" font-size="%.3f" '
                        'text-anchor="%s" fill="%s"%s%s><tspan>%s</tspan></text>'
                        % (item.x, height - item.y + baseline, item.size * PT_MM, anchor, item.color,
                           ' font-weight="bold"' if item.bold else "", editable, escape(item.text)))
    return ('<svg xmlns="http://www.w3.org/2000/svg" xmlns:freecad=%s width="%gmm" height="%gmm" '
            'viewBox="0 0 %g %g">\n%s\n</svg>\n'
            % (quoteattr(FREECAD_NS), page.width, page.height, page.width, page.height, "\n".join(body)))
