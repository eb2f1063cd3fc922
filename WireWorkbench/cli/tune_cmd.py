"""wirewb tune: collision-free machine bending with the fewest tuned points (Tune-It 5).

Writes DIR/program.json (the machine's bend program: tuned angles in the
steps, ``tuned`` filled in) and DIR/report.json (tuned points, the search,
the exact minimum on small wires, timings, the human-bending list).  Exit 1
when no tuning frees the wire (report.json says which bend and why), 2 for
user errors.
"""
import json
import os
import sys
import time

from ..errors import WireWBError
from ..fileio import write_json
from .instructions_cmd import add_paper_argument, human_bending_pdf

DEFAULT_MATERIAL = "aluminium-1.5mm"   # the Tune-It machine's wire (6.3)


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "tune", help="plan collision-free machine bending with the fewest tuned points",
        description="WIRE_FILE is any input `wirewb fit` takes (fitted first) or a bend "
                    "program (.json).")
    parser.add_argument("wire_file", metavar="WIRE_FILE")
    parser.add_argument("--machine", default="tuneit-desktop",
                        help="machine profile with a \"simulation\" body model")
    parser.add_argument("--beam", type=int, default=5, help="beam width (default 5)")
    parser.add_argument("--omega", type=float, default=0.3,
                        help="probability of tuning a collision-free point (default 0.3)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random choices")
    parser.add_argument("--exact-if-under", type=int, default=0, metavar="N",
                        help="also find the exact minimum when the wire has fewer than N bends")
    parser.add_argument("--eps", type=float, default=0.6, metavar="MM",
                        help="fitting tolerance when WIRE_FILE is not a bend program")
    parser.add_argument("--material", default=DEFAULT_MATERIAL,
                        help="wire material when WIRE_FILE is fitted (default %s)" % DEFAULT_MATERIAL)
    parser.add_argument("--out", required=True, help="folder for program.json and report.json")
    parser.add_argument("--instructions", action="store_true",
                        help="also write the sheet for bending the tuned points back, DIR/human-bending.pdf")
    add_paper_argument(parser)
    parser.set_defaults(run=run)


def is_bend_program(path):
    if not path.lower().endswith(".json") or not os.path.isfile(path):
        return False
    try:
        with open(path, encoding="utf-8") as handle:
            return json.load(handle).get("format") == "wirewb-bend-program"
    except (OSError, ValueError, AttributeError):
        return False


def load_program(path, machine, eps, material):
    """(BendProgram, fit seconds) of a bend program file or of any wire `fit` reads."""
    from ..fabrication.bend_program import load
    if is_bend_program(path):
        return load(path), 0.0
    from .fit_cmd import fit_file
    start = time.perf_counter()
    fit = fit_file(path, machine, eps, material=material)
    if fit.problems:
        raise WireWBError("the fitted wire is not fabricable on %s (%s); fix the fit first "
                          "(`wirewb fit`)" % (machine, fit.problems[0]))
    return fit.program, time.perf_counter() - start


def run(args):
    from ..tuneit.machine_model import machine_model
    from ..tuneit.plan import plan_machine_bending
    from ..tuneit.tuning import Untunable
    if args.beam < 1:
        raise WireWBError("--beam must be at least 1, got %d" % args.beam)
    if not 0.0 <= args.omega <= 1.0:
        raise WireWBError("--omega is a probability in [0, 1], got %g" % args.omega)
    if args.exact_if_under < 0:
        raise WireWBError("--exact-if-under must be 0 or more")
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise WireWBError("--out must be a folder, and %s is a file" % args.out)
    model = machine_model(args.machine)
    program, fit_seconds = load_program(args.wire_file, args.machine, args.eps, args.material)
    os.makedirs(args.out, exist_ok=True)
    report_path = os.path.join(args.out, "report.json")

    def progress(fraction):
        print("\rtune: %3.0f%%" % (100 * fraction), end="", file=sys.stderr, flush=True)
    try:
        plan = plan_machine_bending(program, model, args.beam, args.omega, args.seed,
                                    args.exact_if_under, progress, {"fit": fit_seconds})
    except Untunable as exc:
        print(file=sys.stderr)
        if getattr(exc, "plan", None) is not None:
            write_json(exc.plan.to_json(), report_path)
        print("wirewb tune: no tuning frees this wire: %s" % exc, file=sys.stderr)
        return 1
    print(file=sys.stderr)
    write_json(plan.program.to_json(), os.path.join(args.out, "program.json"))
    write_json(plan.to_json(), report_path)
    points = ", ".join("bend %d at %.1f mm (%.0f -> %.0f deg)" % (
        p["bend"], p["s"], p["machine_angle"], p["target_angle"]) for p in plan.tuned_points)
    print("%d bends, %d tuned (greedy %s, optimal %s)%s; collision-free: %s -> %s"
          % (plan.search["bends"], len(plan.tuned_points), plan.search["greedy_tuned"],
             plan.optimal, ": " + points if points else "", plan.collision_free, args.out))
    if args.instructions:
        sheet = os.path.join(args.out, "human-bending.pdf")
        pages = human_bending_pdf(report_path, os.path.join(args.out, "program.json"), sheet, args.paper,
                                  os.path.splitext(os.path.basename(args.wire_file))[0])
        print("tune: %d pages -> %s" % (pages, sheet))
    return 0 if plan.collision_free else 1


def demo_stage(out_dir, results):
    """Demo: the fitted heart tuned for the desktop bender (tune/program.json, report.json),
    and the verdicts the planar reports give on their wires' programs (tune/planar-wires.json)."""
    from ..fabrication.bend_program import load
    from ..fileio import read_json
    from ..tuneit.plan import plan_machine_bending
    folder = os.path.join(out_dir, "tune")
    os.makedirs(folder, exist_ok=True)
    plan = plan_machine_bending(load(results["fit"]["program"]), "tuneit-desktop", seed=0,
                                exact_if_under=12)
    write_json(plan.program.to_json(), os.path.join(folder, "program.json"))
    write_json(plan.to_json(), os.path.join(folder, "report.json"))
    print("  heart: %d bends, %d tuned (greedy %s, optimal %s), collision-free %s -> %s"
          % (plan.search["bends"], len(plan.tuned_points), plan.search["greedy_tuned"],
             plan.optimal, plan.collision_free, folder))
    rows = []
    for source in ("planar", "holding"):         # checked by the planar stage (planar_wires)
        report = read_json(results[source]["report"])
        rows += [dict(wire="%s contour %d" % (source, entry["id"]), machine=report["machine"],
                      **entry["machine_bending"])
                 for entry in report["wires"] if "machine_bending" in entry]
    write_json({"wires": rows}, os.path.join(folder, "planar-wires.json"))
    results["tune"] = {"program": os.path.join(folder, "program.json"),
                       "report": os.path.join(folder, "report.json"),
                       "tuned": len(plan.tuned_points), "collision_free": plan.collision_free,
                       "optimal": plan.optimal,
                       "planar_wires": os.path.join(folder, "planar-wires.json")}
