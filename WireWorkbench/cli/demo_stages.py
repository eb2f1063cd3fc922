"""The demo's stages, in pipeline order (see demo_cmd)."""
import os

from .example import EXAMPLE_MESH, EXAMPLE_PLANES, EXAMPLE_SPACING
from .export_cmd import demo_stage as machine_stage
from .fit_cmd import demo_stage as fit_stage
from .instructions_cmd import demo_stage as instructions_stage
from .planar_cmd import demo_stage as planar_stage
from .planar_wires import holding_stage
from .tune_cmd import demo_stage as tune_stage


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
    """The bend programs of the planar stage's rest shapes (and of the holding sphere) in every
    machine format: built from the rest polylines, not fitted."""
    from .export_cmd import export_all
    made = []
    for source in ("planar", "holding"):
        for wire in (w for w in results[source]["wires"] if "program" in w):   # the wires made
            exported = export_all(wire["program"], out_dir, os.path.join("machine", source))
            print("  %s contour %d: %d machine files" % (source, wire["id"], len(exported["files"])))
            made.append({"source": source, "contour": wire["id"], "program": wire["program"],
                         "files": exported["files"], "refused": exported["refused"]})
    results["planar_wires"] = made


STAGES = [("slice", slice_stage), ("planar", planar_stage), ("holding wires", holding_stage),
          ("planar wires", planar_wires_stage), ("fit", fit_stage), ("tune", tune_stage),
          ("machine", machine_stage), ("instructions", instructions_stage)]
