"""wirewb export: a bend program as a machine program (G-code, firmware commands, LRA table)."""
import datetime
import os

from .. import ROOT
from ..errors import WireWBError
from ..fabrication import bend_program
from ..fabrication.exporters import FORMATS, MODULES, export_program, fabmo, machine_choice, parse_program
from ..fabrication.single_bend import springback
from ..fileio import check_output, write_atomically

EXAMPLE_PROGRAM = os.path.join(ROOT, "examples", "programs", "hook.json")


def add_parser(subparsers):
    parser = subparsers.add_parser("export", help="write a bend program as a machine program")
    parser.add_argument("program", help="bend program (JSON)")
    parser.add_argument("--format", required=True, choices=sorted(FORMATS),
                        help="machine dialect: " + "; ".join("%s: %s" % (k, v[0]) for k, v in FORMATS.items()))
    parser.add_argument("--machine", help="machine profile (default: the program's machine if it speaks "
                                           "the format, else the format's own machine)")
    parser.add_argument("--out", required=True, help="file to write")
    parser.add_argument("--no-header", action="store_true", help="leave out the descriptive header")
    parser.add_argument("--timestamp", action="store_true",
                        help="put the current time in the header (makes the output differ on every run)")
    parser.set_defaults(run=run)


def run(args):
    check_output(args.out, [args.program])
    program = bend_program.load(args.program)
    machine, why = machine_choice(args.format, program, args.machine)
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC") if args.timestamp else None
    content = export_program(program, args.format, machine, header=not args.no_header, timestamp=stamp)
    gap, heading = bend_program.end_gap(parse_program(content, args.format, machine), program)
    write_atomically(args.out, content, [args.program])
    size = ("%d bytes" % len(content)) if isinstance(content, bytes) else ("%d lines" % content.count("\n"))
    print("%s for machine %s: %s -> %s" % (args.format, machine.name, size, args.out))
    print("  machine chosen: %s; %s" % (why, calibration(args.format, machine)))
    print("  the file read back ends %.3f mm and %.3f deg from the program's end (the format's rounding)"
          % (gap, heading))


def calibration(format_name, machine):
    """Which calibration a file carries: always the chosen machine's, the one that bends the wire."""
    if not MODULES[format_name].COMPENSATED:
        return "no springback in %s (geometry for another CAM)" % format_name
    scale, offset = springback(machine)
    text = "springback of %s applied (scale %g, offset %g deg)" % (machine.name, scale, offset)
    if format_name == "fabmo":
        cfg = fabmo.settings(machine)
        text += ", its pin offsets +%g / -%g deg" % (cfg["positive_pin_offset_deg"], cfg["negative_pin_offset_deg"])
    return text


def export_all(program_path, out_dir, subfolder="machine", machine=None):
    """Export one program to every format into out_dir/subfolder and dry-run its send; ``machine``
    as --machine (machine_choice).

    Returns {"files": {format: path}, "refused": {format: reason}, "dry_run": report}.
    A format whose machine the program does not suit is recorded, not fatal.
    """
    from ..fabrication import serial_link
    program = bend_program.load(program_path)
    folder = os.path.join(out_dir, subfolder)
    os.makedirs(folder, exist_ok=True)
    stem = os.path.splitext(os.path.basename(program_path))[0]
    files, refused = {}, {}
    for format_name, (_, extension) in FORMATS.items():
        try:
            chosen = machine_choice(format_name, program, machine)[0]
            path = os.path.join(folder, "%s-%s%s" % (stem, format_name, extension))
            write_atomically(path, export_program(program, format_name, chosen))
            files[format_name] = path
        except WireWBError as exc:
            refused[format_name] = str(exc)
    try:
        outcome, report = serial_link.dry_run(program, serial_link.send_machine(program)[0])
        message = outcome.message
    except WireWBError as exc:
        report, message = {}, "no dry run: %s" % exc
    return {"files": files, "refused": refused, "dry_run": report, "dry_run_message": message}


def demo_stage(out_dir, results):
    """Demo: the example hook in every machine format, plus a dry-run send; the fitted program too."""
    results["machine"] = export_all(EXAMPLE_PROGRAM, out_dir)
    fitted = results.get("fit", {}).get("program")
    if fitted:   # on the machine it was fitted for (--machine): the formats' own machines feed 10-15 mm
        fit_machine = bend_program.load(fitted).machine
        results["machine"]["fit"] = export_all(fitted, out_dir, os.path.join("machine", "fit"), fit_machine)
    for name, made in [("hook", results["machine"])] + ([("fit on %s" % fit_machine, results["machine"]["fit"])]
                                                        if fitted else []):
        print("  %s: %d formats written, %d refused; %s" % (name, len(made["files"]), len(made["refused"]),
                                                           made["dry_run_message"]))
        for format_name, reason in made["refused"].items():
            print("    %s refused: %s" % (format_name, reason))
