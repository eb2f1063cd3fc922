"""The demo's stages, in pipeline order (see demo_cmd)."""
import os

from .. import ROOT

EXAMPLE_MESH = os.path.join(ROOT, "examples", "blob.obj")

STAGES = []
