"""wirewb fit: fit a wire with fabricable lines and arcs (Tune-It section 4)."""
import os

from .. import ROOT
from ..errors import WireWBError
from ..fileio import check_output, json_text, write_all, write_json
from ..limits import check_coordinates
from .arguments import positive_number


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "fit", help="fit a wire with lines and arcs a bending machine can make",
        description="WIRE_FILE is SVG, CSV, JSON, OBJ, Quick, Draw! ndjson or a FreeCAD "
                    "document (.FCStd) with one wire; coordinates in mm.")
    parser.add_argument("wire_file", metavar="WIRE_FILE")
    parser.add_argument("--machine", default="tuneit-desktop", help="machine profile name or file")
    parser.add_argument("--eps", type=float, default=0.6, metavar="MM",
                        help="fitting tolerance epsilon (default 0.6 mm, Tune-It 6.1)")
    parser.add_argument("--method", choices=("dp", "baseline"), default="dp",
                        help="dp: exact, constraints inside (default); baseline: the paper's "
                             "labeling then refitting")
    parser.add_argument("--wire", type=int, default=None, metavar="N",
                        help="which wire of a file holding several (default: the longest)")
    parser.add_argument("--scale", type=positive_number, default=1.0,
                        help="scale the input by this factor first (e.g. SVG icons)")
    parser.add_argument("--material", default="steel-3mm", help="material profile for the program")
    parser.add_argument("--program", default=None, metavar="PATH",
                        help="also write the bend program alone to PATH")
    parser.add_argument("--out", required=True, help="fitted JSON to write")
    parser.set_defaults(run=run)


def load_wire(path, index=None):
    """(points, closed, name) of one wire of a file; FCStd goes through FreeCAD."""
    if path.lower().endswith(".fcstd"):
        if not os.path.isfile(path):
            raise WireWBError("no such file: %s" % path)
        from ..cad.wires import document_polyline
        points, closed, label = document_polyline(path)
        return points, closed, label
    from ..geometry.wire_io import read_wires
    wires = read_wires(path)
    if index is None:
        chosen = max(wires, key=lambda w: w.length())
        if len(wires) > 1:
            print("%s holds %d wires; fitting the longest, %s (choose with --wire N)"
                  % (path, len(wires), chosen.name))
    elif 0 <= index < len(wires):
        chosen = wires[index]
    else:
        raise WireWBError("%s holds %d wires; --wire %d does not exist (0 to %d)"
                          % (path, len(wires), index, len(wires) - 1))
    return chosen.points, chosen.closed, chosen.name


def fit_file(path, machine="tuneit-desktop", eps=0.6, method="dp", wire=None, scale=1.0,
             material="steel-3mm"):
    """Read, fit and return the FitResult of one wire of a file."""
    from ..profiles import load_material
    from ..tuneit.fitting import fit_wire
    if not scale > 0:
        raise WireWBError("--scale must be positive, got %g" % scale)
    points, closed, name = load_wire(path, wire)
    wire_material = load_material(material)
    points = check_coordinates(points * scale, "%s scaled by %g" % (path, scale))
    return fit_wire(points, closed, machine, eps, method,
                    material=wire_material.name, diameter=wire_material.diameter_mm,
                    name=name or os.path.basename(path))


EXAMPLE_CURVE = os.path.join(ROOT, "examples", "curves", "heart.svg")


def demo_stage(out_dir, results):
    """Demo: fit the built-in heart outline, write fit/fitted.json and fit/program.json."""
    folder = os.path.join(out_dir, "fit")
    os.makedirs(folder, exist_ok=True)
    result = fit_file(EXAMPLE_CURVE)
    fitted, program = os.path.join(folder, "fitted.json"), os.path.join(folder, "program.json")
    write_json(result.to_json(), fitted)
    write_json(result.program.to_json(), program)
    print("  %s: %s -> %s" % (os.path.basename(EXAMPLE_CURVE), result.summary(), fitted))
    results["fit"] = {"input": EXAMPLE_CURVE, "fitted": fitted, "program": program,
                      "counts": result.counts, "max_error_mm": result.max_error,
                      "mean_error_mm": result.mean_error}


def run(args):
    inputs = [args.wire_file] + [p for p in (args.machine, args.material) if os.path.isfile(p)]
    for target in filter(None, (args.out, args.program)):
        check_output(target, inputs)
    if args.program and os.path.abspath(args.program) == os.path.abspath(args.out):
        raise WireWBError("--out and --program both name %s; give each its own file" % args.out)
    result = fit_file(args.wire_file, args.machine, args.eps, args.method, args.wire, args.scale,
                      args.material)
    outputs = {args.out: json_text(result.to_json(), args.out)}
    if args.program:
        outputs[args.program] = json_text(result.program.to_json(), args.program)
    write_all(outputs, inputs)   # both or neither
    print("%s -> %s" % (result.summary(), args.out))
    for problem in result.problems:
        print("not fabricable: %s" % problem)
