"""wirewb planar: stable layering and assembly order of sliced contours (Miguel 4.1, 4.2).

Writes DIR/report.json (the keys below stay stable; later stages add keys),
DIR/structure.json (the contours with the chosen pyramids realized, in the
format of `wirewb slice`) and DIR/design.FCStd (the parametric design with
the crossings' layering and an Assembly group of the steps).
"""
import os
import sys
import time

from ..errors import WireWBError
from ..planar import layering
from ..planar import verification as verification_of
from ..profiles import load_material
from ..fileio import check_output, make_folder, write_json
from .arguments import non_negative_number, positive_number
from .slice_cmd import add_shape_arguments

DEFAULT_MATERIAL = "steel-3mm"


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "planar", help="layering and assembly order of a planar-rod structure",
        description="Slice SHAPE_FILE with the planes, then find which wire lies on top at "
                    "each crossing and an order to insert the wires so that every step stands.")
    add_shape_arguments(parser)
    parser.add_argument("--contours", default=None, metavar="ID,ID,...",
                        help="use only these contours (ids as `wirewb slice` numbers them)")
    parser.add_argument("--material", default=DEFAULT_MATERIAL,
                        help="wire material profile (friction, diameter, density)")
    parser.add_argument("--friction", type=non_negative_number, default=None, metavar="MU",
                        help="override the material's friction coefficient")
    parser.add_argument("--window", type=positive_number, default=None, metavar="MM",
                        help="arc length around a crossing that forms its V (default 5 diameters)")
    parser.add_argument("--spacing", type=float, default=None, metavar="MM",
                        help="resample contours to this point spacing before layering")
    parser.add_argument("--out", required=True, help="folder for report.json and design.FCStd")
    parser.set_defaults(run=run)


def parse_contour_ids(text):
    if text is None:
        return None
    try:
        ids = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise WireWBError("--contours takes contour ids separated by commas, e.g. 1,3,4; got '%s'"
                          % text) from None
    if not ids:
        raise WireWBError("--contours names no contour")
    return ids


def layer_structure(structure, material, contour_ids=None, friction=None, window_mm=None,
                    progress=None):
    """(LayeringResult, friction, window) for the named contours of a Structure and a Material."""
    selected = structure.subset(contour_ids)
    result, friction, window_mm = layering.solve_for_material(selected, material, friction, window_mm,
                                                              progress)
    return result, friction, window_mm


def report_of(result, material, friction, window_mm):
    verification, model, signs = verification_of.verify_steps(result, friction, window_mm)
    report = {
        "stable": result.stable,
        "assembly_order": result.assembly_order,
        "crossings": [d.to_json() for d in result.crossings],
        "search": result.search,
        "timings": dict(result.timings, verification=verification["seconds"]),
        "metric": result.metric,
        "modified_contours": result.modified_contours,
        "material": {"name": material.name, "friction": friction},
        "window_mm": window_mm,
        "verification": {k: verification[k] for k in ("order", "steps", "all_stable")},
        "gravity": verification_of.gravity_check(result, material, model, signs),
    }
    report["warnings"] = verification_of.scale_warnings(result.structure, material)
    if not result.stable:
        report["partial_order"] = result.partial_order
        report["blocking_wires"] = result.blocking_wires
        report["blocking_crossings"] = [
            {"contours": list(result.crossings[k].contours), "point": result.crossings[k].point}
            for k in result.blocking_crossings]
        report["advice"] = result.advice
    return report


def planar_report(structure, material, contour_ids=None, progress=None):
    """The report.json dictionary for a Structure (the CLI's logic without files)."""
    result, friction, window_mm = layer_structure(structure, material, contour_ids,
                                                     progress=progress)
    return report_of(result, material, friction, window_mm)


def _print_progress():
    last = [time.perf_counter()]

    def progress(fraction, message):
        now = time.perf_counter()
        if now - last[0] > 0.5:
            print("planar: %3.0f%% %s" % (100 * fraction, message), file=sys.stderr, flush=True)
            last[0] = now
        return True
    return progress


def planar_to_folder(shape_file, plane_texts, out_dir, material, contour_ids=None, friction=None,
                     window_mm=None, spacing=None, progress=None):
    """Slice, layer and write report.json, structure.json and design.FCStd into out_dir.

    Returns (report, LayeringResult).  Nothing is written when a step fails.
    """
    from ..cad.slicing import slice_shape_file
    from ..geometry.planes import parse_plane
    if not plane_texts:
        raise WireWBError("give at least one --plane, e.g. --plane z=10")
    if not os.path.isdir(os.path.dirname(os.path.abspath(out_dir))):
        raise WireWBError("the parent folder of --out does not exist: %s" % out_dir)
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise WireWBError("--out must be a folder, and %s is a file" % out_dir)
    outputs = [os.path.join(out_dir, name) for name in ("design.FCStd", "structure.json", "report.json")]
    for path in outputs if os.path.isdir(out_dir) else ():
        check_output(path, [shape_file])
    make_folder(out_dir, probe=True)
    planes = [parse_plane(text) for text in plane_texts]
    start = time.perf_counter()
    sliced = slice_shape_file(shape_file, planes, spacing)
    slicing_seconds = time.perf_counter() - start
    result, friction, window_mm = layer_structure(
        sliced.structure, material, contour_ids, friction, window_mm, progress)
    report = report_of(result, material, friction, window_mm)
    report["timings"]["slicing"] = slicing_seconds
    report["warnings"] = sliced.warnings + report["warnings"]
    make_folder(out_dir)
    # the design first: it is the step that can fail, and then nothing is written
    report["design"] = _write_design(shape_file, planes, spacing, result, material, friction,
                                     outputs[0])
    write_json(result.structure.to_json(), os.path.join(out_dir, "structure.json"))
    report["structure_json"] = "structure.json"
    write_json(report, os.path.join(out_dir, "report.json"))
    return report, result


def run(args):
    report, result = planar_to_folder(args.shape_file, args.plane, args.out, load_material(args.material),
                                      parse_contour_ids(args.contours), args.friction, args.window,
                                      args.spacing, _print_progress())
    print("planar: %s; order %s; %d nodes, %d LPs, %.3f s -> %s"
          % ("stable" if result.stable else "NOT stable", result.assembly_order,
             result.search["nodes"], result.search["lps"], result.timings["layering"], args.out))
    for warning in report["warnings"]:
        print("warning: %s" % warning)
    if not result.stable:
        for line in result.advice:
            print("advice: %s" % line)


def _write_design(shape_file, planes, spacing, result, material, friction, path):
    """design.FCStd: the sliced design with the layering written into it (features layer)."""
    from ..features.assembly import apply_layering
    from ..features.design import write_design

    chosen = {c.id for c in result.structure.contours}

    def add_layering(doc, contours, structure_group):
        for contour in contours:     # --contours: the others are left out, as in the GUI
            contour.Included = contour.ContourId in chosen
        doc.recompute()
        apply_layering(doc, structure_group, result, material.name, friction)

    write_design(shape_file, planes, path, spacing or 0.0, decorate=add_layering)
    return os.path.basename(path)


def demo_stage(out_dir, results):
    """Demo: the example sliced and layered -> out_dir/planar/{report,structure}.json, design.FCStd."""
    from .demo_stages import EXAMPLE_MESH, EXAMPLE_PLANES, EXAMPLE_SPACING
    folder = os.path.join(out_dir, "planar")
    report, result = planar_to_folder(EXAMPLE_MESH, EXAMPLE_PLANES, folder, load_material(DEFAULT_MATERIAL),
                                      spacing=EXAMPLE_SPACING)
    print("  %s; insert the wires in the order %s (%d nodes, %d LPs, %.3f s) -> %s"
          % ("stable" if result.stable else "NOT stable", result.assembly_order, result.search["nodes"],
             result.search["lps"], result.timings["layering"], folder))
    results["planar"] = {"report": os.path.join(folder, "report.json"),
                         "structure_json": os.path.join(folder, "structure.json"),
                         "design": os.path.join(folder, "design.FCStd"), "stable": report["stable"],
                         "assembly_order": report["assembly_order"],
                         "layering_seconds": report["timings"]["layering"]}
