"""The built-in example every demo stage runs on."""
import os

from .. import ROOT

EXAMPLE_MESH = os.path.join(ROOT, "examples", "blob.obj")
# four planes that cut the built-in blob into 4 contours with 10 crossings (the paper's Teddy size)
EXAMPLE_PLANES = ["z=40", "x=0", "y=0", "origin=25,0,40 normal=1,0,0.4"]
EXAMPLE_SPACING = 4.0          # mm between contour points
