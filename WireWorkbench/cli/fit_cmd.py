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
                        help="fit only wire N of a file holding several (default: every wire)")
    parser.add_argument("--scale", type=positive_number, default=1.0,
                        help="scale the input by this factor first, before SVG and FreeCAD curves "
                             "are sampled (e.g. icons)")
    parser.add_argument("--no-split", action="store_true",
                        help="refuse corners the machine cannot bend instead of splitting the "
                             "wire there into pieces, one program each")
    parser.add_argument("--material", default="steel-3mm", help="material profile for the program")
    parser.add_argument("--program", default=None, metavar="PATH",
                        help="also write the bend program alone to PATH (several pieces: "
                             "PATH with -1, -2, ... before its extension)")
    parser.add_argument("--out", required=True, help="fitted JSON to write")
    parser.set_defaults(run=run)


def load_wires(path, index=None, scale=1.0):
    """[(points, closed, name)] of the wires of a file (only wire ``index``
    when given), scaled by ``scale``; FCStd goes through FreeCAD."""
    if not scale > 0:
        raise WireWBError("--scale must be positive, got %g" % scale)
    if path.lower().endswith(".fcstd"):
        if not os.path.isfile(path):
            raise WireWBError("no such file: %s" % path)
        from ..cad.wires import document_polyline
        points, closed, label = document_polyline(path, scale=scale)
        return [(check_coordinates(points, "%s scaled by %g" % (path, scale)), closed, label)]
    from ..geometry.wire_io import read_wires
    wires = read_wires(path, scale)
    if index is None or 0 <= index < len(wires):
        return [(check_coordinates(w.points, "%s scaled by %g" % (path, scale)), w.closed, w.name)
                for w in (wires if index is None else [wires[index]])]
    raise WireWBError("%s holds %d wires; --wire %d does not exist (0 to %d)"
                      % (path, len(wires), index, len(wires) - 1))


def fit_file(path, machine="tuneit-desktop", eps=0.6, method="dp", wire=None, scale=1.0,
             material="steel-3mm"):
    """Read, fit and return the FitResult of one wire of a file (the longest
    unless ``wire`` picks one)."""
    from ..geometry.polyline import length
    wires = load_wires(path, wire, scale)
    points, closed, name = max(wires, key=lambda w: length(w[0], w[1]))
    return _fit(points, closed, name or os.path.basename(path), machine, eps, method, material)


def _fit(points, closed, name, machine, eps, method, material, split=None):
    from ..profiles import load_material
    from ..tuneit.fitting import fit_pieces, fit_wire
    wire_material = load_material(material)
    options = dict(method=method, material=wire_material.name, diameter=wire_material.diameter_mm,
                   name=name)
    if split is None:
        return fit_wire(points, closed, machine, eps, **options)
    return fit_pieces(points, closed, machine, eps, split, **options)


def fit_drawing(path, machine="tuneit-desktop", eps=0.6, method="dp", wire=None, scale=1.0,
                material="steel-3mm", split=True):
    """Every wire of a file (or wire ``wire``), each split at the corners the
    machine cannot bend unless ``split`` is False: ([(wire name, Piece,
    FitResult)], [(wire name, the corner's message)])."""
    from ..geometry.polyline import length
    from ..tuneit.fitting import bending_machine, corner_message
    fitted, splits = [], []
    machine = bending_machine(machine)
    wires = load_wires(path, wire, scale)
    for number, (points, closed, name) in enumerate(wires):
        name = name or "%s#%d" % (os.path.basename(path), number)
        if len(wires) > 1 and length(points, closed) < machine.min_line_mm:
            print("%s: skipped: %.2f mm long, shorter than any line machine '%s' feeds (%g mm)"
                  % (name, length(points, closed), machine.name, machine.min_line_mm))
            continue
        try:
            pieces, corners = _fit(points, closed, name, machine, eps, method, material, split)
        except WireWBError as exc:
            raise WireWBError("%s: %s" % (name, exc) if len(wires) > 1 else str(exc)) from None
        fitted += [(name, piece, fit) for piece, fit in pieces]
        splits += [(name, corner_message(points, [corner], machine)) for corner in corners]
    if not fitted:
        raise WireWBError("%s: every wire is shorter than L_min %g mm of machine '%s'"
                          % (path, machine.min_line_mm, machine.name))
    return fitted, splits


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


def numbered(path, number):
    stem, extension = os.path.splitext(path)
    return "%s-%d%s" % (stem, number, extension)


def run(args):
    inputs = [args.wire_file] + [p for p in (args.machine, args.material) if os.path.isfile(p)]
    for target in filter(None, (args.out, args.program)):
        check_output(target, inputs)
    if args.program and os.path.abspath(args.program) == os.path.abspath(args.out):
        raise WireWBError("--out and --program both name %s; give each its own file" % args.out)
    fitted, splits = fit_drawing(args.wire_file, args.machine, args.eps, args.method, args.wire,
                                 args.scale, args.material, not args.no_split)
    for name, message in splits:
        print("%s: split: %s" % (name, message))
    if len(fitted) == 1:
        result = fitted[0][2]
        outputs = {args.out: json_text(result.to_json(), args.out)}
        programs = {args.program: result.program} if args.program else {}
    else:
        outputs = {args.out: json_text({"pieces": [dict(wire=name, first_point=piece.first, last_point=piece.last,
                                                        **result.to_json()) for name, piece, result in fitted],
                                        "splits": [{"wire": name, "why": message} for name, message in splits]},
                                       args.out)}
        programs = {numbered(args.program, number): result.program
                    for number, (_, _, result) in enumerate(fitted, start=1)} if args.program else {}
    outputs.update((path, json_text(program.to_json(), path)) for path, program in programs.items())
    write_all(outputs, inputs)   # every file or none
    for number, (name, piece, result) in enumerate(fitted, start=1):
        where = "" if len(fitted) == 1 else "piece %d (%s, points %d to %d): " % (
            number, name, piece.first, piece.last)
        print("%s%s -> %s" % (where, result.summary(), args.out))
        for problem in result.problems:
            print("not fabricable: %s" % problem)
