"""wirewb export: a bend program as a machine program (G-code, firmware commands, LRA table)."""
import datetime
import os

from .. import ROOT
from ..errors import WireWBError
from ..fabrication import bend_program
from ..fabrication.exporters import FORMATS, default_machine, export_program
from ..fileio import check_output, write_atomically
from ..profiles import list_profiles, load_machine

EXAMPLE_PROGRAM = os.path.join(ROOT, "examples", "programs", "hook.json")


def add_parser(subparsers):
    parser = subparsers.add_parser("export", help="write a bend program as a machine program")
    parser.add_argument("program", help="bend program (JSON)")
    parser.add_argument("--format", required=True, choices=sorted(FORMATS),
                        help="machine dialect: " + "; ".join("%s: %s" % (k, v[0]) for k, v in FORMATS.items()))
    parser.add_argument("--machine", help="machine profile (default: the program's machine)")
    parser.add_argument("--out", required=True, help="file to write")
    parser.add_argument("--no-header", action="store_true", help="leave out the descriptive header")
    parser.add_argument("--timestamp", action="store_true",
                        help="put the current time in the header (makes the output differ on every run)")
    parser.set_defaults(run=run)


def program_machine(program, name):
    chosen = name or program.machine
    if not chosen:
        raise WireWBError("the program names no machine; pass --machine (one of %s)"
                          % ", ".join(list_profiles("machines")))
    return load_machine(chosen)


def run(args):
    check_output(args.out, [args.program])
    program = bend_program.load(args.program)
    machine = program_machine(program, args.machine)
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC") if args.timestamp else None
    content = export_program(program, args.format, machine, header=not args.no_header, timestamp=stamp)
    write_atomically(args.out, content, [args.program])
    size = ("%d bytes" % len(content)) if isinstance(content, bytes) else ("%d lines" % content.count("\n"))
    print("%s for machine %s: %s -> %s" % (args.format, machine.name, size, args.out))


def export_all(program_path, out_dir, subfolder="machine"):
    """Export one program to every format into out_dir/subfolder and dry-run its send.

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
            machine = default_machine(format_name, program)
            path = os.path.join(folder, "%s-%s%s" % (stem, format_name, extension))
            write_atomically(path, export_program(program, format_name, machine))
            files[format_name] = path
        except WireWBError as exc:
            refused[format_name] = str(exc)
    try:
        outcome, report = serial_link.dry_run(program, program_machine(program, None))
        message = outcome.message
    except WireWBError as exc:
        report, message = {}, "no dry run: %s" % exc
    return {"files": files, "refused": refused, "dry_run": report, "dry_run_message": message}


def demo_stage(out_dir, results):
    """Demo: the example hook in every machine format, plus a dry-run send; the fitted program too."""
    results["machine"] = export_all(EXAMPLE_PROGRAM, out_dir)
    fitted = results.get("fit", {}).get("program")
    if fitted:
        results["machine"]["fit"] = export_all(fitted, out_dir, os.path.join("machine", "fit"))
    for name, made in [("hook", results["machine"])] + ([("fit", results["machine"]["fit"])] if fitted else []):
        print("  %s: %d formats written, %d refused; %s" % (name, len(made["files"]), len(made["refused"]),
                                                           made["dry_run_message"]))
        for format_name, reason in made["refused"].items():
            print("    %s refused: %s" % (format_name, reason))
