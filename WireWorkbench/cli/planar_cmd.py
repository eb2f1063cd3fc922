"""wirewb planar: stable layering and assembly order of sliced contours (Miguel 4.1, 4.2).

Writes DIR/report.json (the keys below stay stable; later stages add keys),
DIR/structure.json (the layered contours as sliced, in the format of
`wirewb slice`: the layering's rigidly turned V's are its model, not wires) and DIR/design.FCStd (the parametric design with
the crossings' layering and an Assembly group of the steps).  The wires stage
(planar_wires.py) then makes the target and rest shapes: structure.json holds
the target polylines, DIR/wires and DIR/programs one drawing and program per wire.
"""
import os
import time

from ..errors import WireWBError
from ..planar.report import layer_and_report
from ..planar.subsets import largest_stable_report
from ..profiles import load_material
from ..fileio import check_output, json_text, make_folder
from .arguments import non_negative_number, positive_number
from .instructions_cmd import add_paper_argument, assembly_pdf, progress_printer
from .slice_cmd import add_shape_arguments
from . import planar_wires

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
    parser.add_argument("--largest-stable", action="store_true",
                        help="when the contours have no stable order, layer the largest stable subset "
                             "found and say which contours it leaves out")
    planar_wires.add_arguments(parser)
    parser.add_argument("--out", required=True, help="folder for report.json and design.FCStd")
    parser.add_argument("--instructions", action="store_true",
                        help="also write the printable assembly booklet, DIR/assembly.pdf")
    add_paper_argument(parser)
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


def planar_to_folder(shape_file, plane_texts, out_dir, material, contour_ids=None, friction=None,
                     window_mm=None, spacing=None, progress=None, scale=1.0, largest_stable=False,
                     machine="none", torque_fraction=None, cuts=()):
    """Slice (once, in the design document), layer, make the wires for ``machine`` (target
    and rest shapes, preload: planar_wires) and write report.json, structure.json,
    design.FCStd and the wires' files into out_dir.

    The document's Sections object is the one slicing; the layering runs on
    its structure, and its results go back onto the Crossing objects by id.
    largest_stable: when the selected contours have no stable order, layer
    the largest stable subset found instead (planar.subsets) and say which
    contours it leaves out.  Returns (report, LayeringResult).  Nothing is
    written when a step fails.
    """
    from ..features.assembly import apply_layering
    from ..features.design import write_design
    from ..features.structure import structure_data
    from ..features.wire_shapes import write_wires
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
    made = {}

    def layer_in_design(doc, contours, structure_group):
        made["slicing"] = time.perf_counter() - start
        if structure_group is None:
            raise WireWBError("the planes give %d contour(s); layering needs at least two crossing contours"
                              % len(contours))
        sliced = structure_data(structure_group)
        sliced_warnings = list(structure_group.Contours[0].Sections.Warnings)
        chosen = sliced.subset(contour_ids)
        result, report = layer_and_report(chosen, material, None, friction, window_mm, progress)
        if largest_stable and not result.stable:
            result, report = largest_stable_report(chosen, result, material, friction, window_mm, progress)
        report["warnings"] = sliced_warnings + report["warnings"]
        wire_keys, wires, machine_profile, programs = planar_wires.wires_stage(
            chosen, result, material, report["material"]["friction"], report["window_mm"], machine,
            torque_fraction or planar_wires.DEFAULT_TORQUE_FRACTION, cuts, progress)
        report.update(wire_keys)
        if wires is not None:
            report["timings"].update(wires.timings)
        if "holds" in report:        # the verdict on the wires as made, not on the layering's V's
            report["layering_stable"], report["stable"] = report["stable"], report["holds"]["stable"]
        for contour in contours:     # --contours, --largest-stable: the others are left out, as in the GUI
            contour.Included = contour.ContourId in {c.id for c in result.structure.contours}
        doc.recompute()
        assembly = apply_layering(doc, structure_group, result, report, material.name,
                                  report["material"]["friction"])
        if wires is not None:        # target and rest shapes as features, the steps on the targets
            write_wires(structure_group, assembly, wires, wire_keys, machine_profile.name,
                        torque_fraction or planar_wires.DEFAULT_TORQUE_FRACTION)
        made.update(result=result, report=report, wires=wires, programs=programs,
                    layered=chosen.subset([c.id for c in result.structure.contours]))

    def files_beside_design():
        """Every file beside the design, written with it (fileio.write_all): all or none."""
        report, wires = made["report"], made["wires"]
        report["timings"]["slicing"] = made["slicing"]
        report["timings"]["total"] = time.perf_counter() - start
        report["design"], report["structure_json"] = "design.FCStd", "structure.json"
        files = planar_wires.wire_files(wires, report, material, made["programs"], out_dir) \
            if wires is not None else {}
        structure = (wires.target_structure if wires is not None else made["layered"]).to_json()
        for name, data in (("structure.json", structure), ("report.json", report)):
            files[os.path.join(out_dir, name)] = json_text(data, name)
        return files

    write_design(shape_file, planes, os.path.join(out_dir, "design.FCStd"), spacing or 0.0,
                 decorate=layer_in_design, scale=scale, outputs=files_beside_design, make_folders=True)
    report, result = made["report"], made["result"]
    return report, result


def run(args):
    report, result = planar_to_folder(args.shape_file, args.plane, args.out, load_material(args.material),
                                      parse_contour_ids(args.contours), args.friction, args.window,
                                      args.spacing, progress_printer("planar"), args.scale, args.largest_stable,
                                      args.machine, args.torque_fraction, args.cut)
    subset = report.get("largest_stable_subset")
    if subset:
        print("planar: no stable order for all %d contours; the largest stable subset found leaves out "
              "contours %s" % (subset["of"], ", ".join(map(str, subset["left_out"]))))
    print("planar: %s; order %s; %d nodes, %d LPs, %.3f s -> %s"
          % ("stable" if result.stable else "NOT stable", result.assembly_order,
             result.search["nodes"], result.search["lps"], result.timings["layering"], args.out))
    planar_wires.print_summary(report)
    for warning in report["warnings"]:
        print("warning: %s" % warning)
    if args.instructions:
        pdf = os.path.join(args.out, "assembly.pdf")
        pages = assembly_pdf(args.out, pdf, args.paper, _name_of(args.shape_file), progress_printer("planar"))
        print("planar: %d pages -> %s" % (pages, pdf))
    if not result.stable:
        for line in result.advice:
            print("advice: %s" % line)
    # scripts can tell: 0 only when the order stands and the wires made hold (2: a user error)
    return 0 if report["stable"] else 1


def _name_of(shape_file):
    return os.path.splitext(os.path.basename(shape_file))[0]


def demo_stage(out_dir, results):
    """Demo: the example sliced and layered -> out_dir/planar/{report,structure}.json, design.FCStd,
    the wires made for the DIWire-like bender, and its per-wire results (planar.wires)."""
    from .example import EXAMPLE_MESH, EXAMPLE_PLANES, EXAMPLE_SPACING
    folder = os.path.join(out_dir, "planar")
    material = load_material(DEFAULT_MATERIAL)
    report, result = planar_to_folder(EXAMPLE_MESH, EXAMPLE_PLANES, folder, material, spacing=EXAMPLE_SPACING,
                                      machine=planar_wires.DEFAULT_MACHINE)
    planar_wires.print_summary(report)
    print("  %s; insert the wires in the order %s (%d nodes, %d LPs, %.3f s) -> %s"
          % ("stable" if result.stable else "NOT stable", result.assembly_order, result.search["nodes"],
             result.search["lps"], result.timings["layering"], folder))
    results["planar"] = {"report": os.path.join(folder, "report.json"),
                         "structure_json": os.path.join(folder, "structure.json"),
                         "design": os.path.join(folder, "design.FCStd"), "stable": result.stable,
                         "wires_hold": report["stable"], "assembly_order": report["assembly_order"],
                         "material": material.name, "layering_seconds": report["timings"]["layering"],
                         "wires": _demo_wires(result, planar_wires.demo_summary(report, folder))}


def _demo_wires(result, made):
    """The per-wire results (planar.wires) in insertion order, with the files the wires stage made."""
    from ..planar.wires import in_order, wire_results
    files = {entry["id"]: entry for entry in made}
    return [dict(wire, points=wire["points"].tolist(), **files.get(wire["contour"], {}))
            for wire in in_order(wire_results(result))]
