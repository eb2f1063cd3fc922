"""The demo's stages, in pipeline order (see demo_cmd)."""
import os

from .. import ROOT

EXAMPLE_MESH = os.path.join(ROOT, "examples", "blob.obj")
# four planes that cut the built-in blob into 4 contours with 10 crossings (the paper's Teddy size)
EXAMPLE_PLANES = ["z=40", "x=0", "y=0", "origin=25,0,40 normal=1,0,0.4"]


def slice_stage(out_dir, results):
    """Slice the example into contours and crossings: JSON and a parametric FreeCAD design."""
    from ..features.design import write_design
    from ..geometry.planes import parse_plane
    from ..fileio import write_json
    from .slice_cmd import slice_to_json
    folder = os.path.join(out_dir, "slice")
    os.makedirs(folder, exist_ok=True)
    data, _ = slice_to_json(EXAMPLE_MESH, EXAMPLE_PLANES, spacing=4.0)
    contours_json = os.path.join(folder, "contours.json")
    write_json(data, contours_json)
    design = os.path.join(folder, "design.FCStd")
    counts = write_design(EXAMPLE_MESH, [parse_plane(p) for p in EXAMPLE_PLANES], design, spacing=4.0)
    print("  %d contours, %d crossings -> %s, %s" % (counts["contours"], counts["crossings"],
                                                   contours_json, design))
    results["slice"] = {"contours_json": contours_json, "design": design, **counts}


STAGES = [("slice", slice_stage)]


from .planar_cmd import demo_stage as planar_stage  # noqa: E402  (after the slice stage)

STAGES.append(("planar", planar_stage))


def fit_stage(out_dir, results):
    """Fit the example curve with fabricable lines and arcs (Tune-It 4) and write its program."""
    from .fit_cmd import demo_stage
    demo_stage(out_dir, results)


STAGES.append(("fit", fit_stage))


from .export_cmd import demo_stage as machine_stage  # noqa: E402  (after the fit stage)

STAGES.append(("machine", machine_stage))
