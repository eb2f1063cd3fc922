"""The demo's stages, in pipeline order (see demo_cmd)."""
import os

from .. import ROOT

EXAMPLE_MESH = os.path.join(ROOT, "examples", "blob.obj")

STAGES = []


def fit_stage(out_dir, results):
    """Fit the example curve with fabricable lines and arcs (Tune-It 4) and write its program."""
    from .fit_cmd import demo_stage
    demo_stage(out_dir, results)


STAGES.append(("fit", fit_stage))
