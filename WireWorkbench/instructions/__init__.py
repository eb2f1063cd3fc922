"""Printable instructions: the assembly booklet (Miguel et al. 2016, section 4.2's order and
layering, for the person assembling) and the human-bending sheet (Tune-It section 5's tuned
points, bent back by hand).  Pure Python: the layout builds Page objects of lines, circles
and texts placed in millimetres on the paper; render_pdf (matplotlib) and render_svg (for
TechDraw pages) draw the same pages.  No FreeCAD here.
"""
