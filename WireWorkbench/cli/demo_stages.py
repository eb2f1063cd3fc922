"""The demo's stages, in pipeline order (see demo_cmd)."""
import os

from .. import ROOT

EXAMPLE_MESH = os.path.join(ROOT, "examples", "blob.obj")
# four planes that cut the built-in blob into 4 contours with 10 crossings (the paper's Teddy size)
EXAMPLE_PLANES = ["z=40", "x=0", "y=0", "origin=25,0,40 normal=1,0,0.4"]
EXAMPLE_SPACING = 4.0          # mm between contour points
PLANAR_WIRE_MACHINE = "grbl-bender"
PLANAR_WIRE_EPS = 1.0          # mm: the realized crossings' small kinks need a little slack


def slice_stage(out_dir, results):
    """Slice the example into contours and crossings: JSON and a parametric FreeCAD design."""
    from ..features.design import write_design
    from ..fileio import write_json
    from ..geometry.planes import parse_plane
    from .slice_cmd import slice_to_json
    folder = os.path.join(out_dir, "slice")
    os.makedirs(folder, exist_ok=True)
    data, _ = slice_to_json(EXAMPLE_MESH, EXAMPLE_PLANES, spacing=EXAMPLE_SPACING)
    contours_json = os.path.join(folder, "contours.json")
    write_json(data, contours_json)
    design = os.path.join(folder, "design.FCStd")
    counts = write_design(EXAMPLE_MESH, [parse_plane(p) for p in EXAMPLE_PLANES], design,
                          spacing=EXAMPLE_SPACING)
    print("  %d contours, %d crossings -> %s, %s" % (counts["contours"], counts["crossings"],
                                                   contours_json, design))
    results["slice"] = {"contours_json": contours_json, "design": design, **counts}


def planar_wires_stage(out_dir, results):
    """Each layered wire of the planar stage fitted for the bender and turned into machine files."""
    from ..fileio import write_json
    from .export_cmd import export_all
    from .fit_cmd import fit_file
    structure_json = results["planar"]["structure_json"]
    folder = os.path.join(out_dir, "planar", "programs")
    os.makedirs(folder, exist_ok=True)
    made = []
    for step, contour_id in enumerate(results["planar"]["assembly_order"], start=1):
        fit = fit_file(structure_json, PLANAR_WIRE_MACHINE, PLANAR_WIRE_EPS, wire=contour_id - 1)
        program = os.path.join(folder, "step%d-contour%d.json" % (step, contour_id))
        write_json(fit.program.to_json(), program)
        exported = export_all(program, out_dir, os.path.join("machine", "planar"))
        print("  step %d, contour %d: %s; %d machine files" % (step, contour_id, fit.summary(),
                                                              len(exported["files"])))
        made.append({"step": step, "contour": contour_id, "program": program,
                     "counts": fit.counts, "max_error_mm": fit.max_error,
                     "files": exported["files"], "refused": exported["refused"]})
    results["planar_wires"] = made


from .planar_cmd import demo_stage as planar_stage  # noqa: E402  (the stages import these names)
from .fit_cmd import demo_stage as fit_stage  # noqa: E402
from .export_cmd import demo_stage as machine_stage  # noqa: E402
from .tune_cmd import demo_stage as tune_stage  # noqa: E402

STAGES = [("slice", slice_stage), ("planar", planar_stage), ("planar wires", planar_wires_stage),
          ("fit", fit_stage), ("tune", tune_stage), ("machine", machine_stage)]
