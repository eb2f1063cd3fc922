"""The demo's stages, in pipeline order (see demo_cmd)."""
import os

from .example import EXAMPLE_MESH, EXAMPLE_PLANES, EXAMPLE_SPACING
from .export_cmd import demo_stage as machine_stage
from .fit_cmd import demo_stage as fit_stage
from .planar_cmd import demo_stage as planar_stage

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
    """Each layered wire of the planar stage (planar.wires.wire_results, in insertion order)
    fitted for the bender and turned into machine files."""
    import numpy as np
    from ..fileio import write_json
    from ..profiles import load_material
    from ..tuneit.fitting import fit_wire
    from .export_cmd import export_all
    material = load_material(results["planar"]["material"])
    folder = os.path.join(out_dir, "planar", "programs")
    os.makedirs(folder, exist_ok=True)
    made = []
    for wire in results["planar"]["wires"]:
        step, contour_id = wire["step"], wire["contour"]
        fit = fit_wire(np.array(wire["points"]), wire["closed"], PLANAR_WIRE_MACHINE, PLANAR_WIRE_EPS,
                       material=material.name, diameter=material.diameter_mm, name="contour %d" % contour_id)
        program = os.path.join(folder, "step%d-contour%d.json" % (step, contour_id))
        write_json(fit.program.to_json(), program)
        exported = export_all(program, out_dir, os.path.join("machine", "planar"))
        print("  step %d, contour %d: %s; %d machine files" % (step, contour_id, fit.summary(),
                                                              len(exported["files"])))
        made.append({"step": step, "contour": contour_id, "program": program,
                     "counts": fit.counts, "max_error_mm": fit.max_error,
                     "files": exported["files"], "refused": exported["refused"]})
    results["planar_wires"] = made


STAGES = [("slice", slice_stage), ("planar", planar_stage), ("planar wires", planar_wires_stage),
          ("fit", fit_stage), ("machine", machine_stage)]
