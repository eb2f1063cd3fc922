"""wirewb instructions: printable instructions (PDF) from a design or a pipeline's output.

SOURCE is a design document (.FCStd with an assembly), a `wirewb planar` output folder
(report.json, structure.json, programs/ when the rest stage wrote them) or its report.json,
or a `wirewb tune` output folder / report.json (tuned points and program.json beside):
an assembly booklet from the first kinds, a human-bending sheet from the last.
"""
import glob
import json
import os
import re
import sys
import time

from ..errors import WireWBError
from ..fabrication import bend_program
from ..progress import progress_part

PAPERS = ("a4", "letter")


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "instructions", help="assembly booklet or human-bending sheet as PDF",
        description=__doc__.splitlines()[2].strip() + " " + " ".join(
            line.strip() for line in __doc__.splitlines()[3:6]))
    parser.add_argument("source", metavar="SOURCE", help="DESIGN.FCStd, or a planar/tune output folder or report.json")
    parser.add_argument("--out", required=True, help="PDF file to write")
    add_paper_argument(parser)
    parser.add_argument("--name", default=None, help="the sculpture's name on the pages")
    parser.add_argument("--techdraw", action="store_true",
                        help="also add the pages to the design document as TechDraw pages (FCStd only)")
    parser.set_defaults(run=run)


def add_paper_argument(parser):
    parser.add_argument("--paper", choices=PAPERS, default="a4", help="paper size (default a4)")


def _read_json(path):
    try:
        with open(path, encoding="utf-8") as handle:
            return json.load(handle)
    except OSError as exc:
        raise WireWBError("cannot read %s: %s" % (path, exc.strerror)) from None
    except ValueError as exc:
        raise WireWBError("%s is not valid JSON: %s" % (path, exc)) from None


def folder_programs(folder):
    """{wire id: BendProgram} from folder/programs: <id>.json (rest stage) or step<k>-contour<id>.json."""
    programs = {}
    for path in sorted(glob.glob(os.path.join(folder, "programs", "*.json"))):
        match = re.fullmatch(r"(?:step\d+-contour)?(\d+)\.json", os.path.basename(path))
        if match:
            programs[int(match.group(1))] = bend_program.load(path)
    return programs


def assembly_pages_of_folder(folder, paper="a4", name=None, progress=None):
    from ..instructions.booklet import assembly_pages, booklet_data
    report = _read_json(os.path.join(folder, "report.json"))
    structure = _read_json(os.path.join(folder, report.get("structure_json", "structure.json")))
    name = name or report.get("name") or os.path.basename(os.path.abspath(folder))
    return assembly_pages(booklet_data(report, structure, folder_programs(folder), name), paper, progress)


def progress_printer(command):
    """A progress callback printing '<command>: NN% message' to stderr, at most twice a second."""
    last = [time.perf_counter()]

    def progress(fraction, message):
        now = time.perf_counter()
        if now - last[0] > 0.5:
            print("%s: %3.0f%% %s" % (command, 100 * fraction, message), file=sys.stderr, flush=True)
            last[0] = now
        return True
    return progress


def halves(progress):
    """(layout, rendering) progress callbacks sharing one 0..1 scale (None: none)."""
    return progress_part(progress, 0.0, 0.5), progress_part(progress, 0.5, 1.0)


def assembly_pdf(folder, path, paper="a4", name=None, progress=None):
    """The booklet of a `wirewb planar` output folder written to path; returns the page count."""
    from ..instructions.render_pdf import write_pdf
    layout, rendering = halves(progress)
    pages = assembly_pages_of_folder(folder, paper, name, layout)
    write_pdf(pages, path, "%s: assembly instructions" % (name or os.path.basename(folder)), rendering)
    return len(pages)


def human_bending_pdf(report, program, path, paper="a4", name=None):
    """The human-bending sheet of a tuned wire; report and program as dicts/objects or paths.

    report: the tune report ({"tuned_points": [...]}, or None to use the program's "tuned");
    program: a BendProgram, its JSON dict or a path.  Returns the page count.
    """
    from ..instructions.human_bending import human_bending_pages
    from ..instructions.render_pdf import write_pdf
    if isinstance(report, str):
        report = _read_json(report)
    if isinstance(program, str):
        program = bend_program.load(program)
    elif isinstance(program, dict):
        program = bend_program.from_json(program)
    name = name or (report or {}).get("name") or program.name or "wire"
    pages = human_bending_pages(report or {}, program, paper, name)
    write_pdf(pages, path, "%s: human bending" % name)
    return len(pages)


def _tune_program(folder, report):
    name = report["program"] if isinstance(report.get("program"), str) else "program.json"
    path = os.path.join(folder, name)
    if not os.path.isfile(path):
        raise WireWBError("%s has tuned points but no %s beside it" % (folder, name))
    return path


def _check_output(path):
    if not path.lower().endswith(".pdf"):
        raise WireWBError("--out must name a .pdf file, got %s" % path)
    if not os.path.isdir(os.path.dirname(os.path.abspath(path))):
        raise WireWBError("cannot write %s: its folder does not exist" % path)


def document_pdf(path, out, paper="a4", name=None, techdraw=False):
    """Booklet of a design document (with the bend programs in programs/ beside it); with
    techdraw, the same pages also saved into the document as TechDraw pages."""
    from ..cad.freecad_env import import_freecad
    from ..cad.shapes import opened_document
    from ..instructions.render_pdf import write_pdf
    if not os.path.isfile(path):
        raise WireWBError("no such file: %s" % path)
    import_freecad()
    from ..features.instructions import booklet_source, design_name, make_instructions
    from ..instructions.booklet import assembly_pages, booklet_data
    programs = folder_programs(os.path.dirname(os.path.abspath(path)))
    with opened_document(path) as doc:
        name = name or design_name(doc)
        if techdraw:
            pages, _ = make_instructions(doc, paper, programs, name=name)
        else:
            report, structure = booklet_source(doc)
            pages = assembly_pages(booklet_data(report, structure, programs, name), paper)
        write_pdf(pages, out, "%s: assembly instructions" % name)
        if techdraw:
            from ..fileio import save_document
            save_document(doc, path)
    return len(pages)


def run(args):
    _check_output(args.out)
    source = args.source
    if source.lower().endswith(".fcstd"):
        count = document_pdf(source, args.out, args.paper, args.name, args.techdraw)
        kind = "assembly booklet"
    else:
        if args.techdraw:
            raise WireWBError("--techdraw adds pages to a design document: give the .FCStd")
        folder = source if os.path.isdir(source) else os.path.dirname(os.path.abspath(source))
        report_path = source if not os.path.isdir(source) else os.path.join(folder, "report.json")
        if not os.path.isfile(report_path):
            raise WireWBError("%s holds no report.json: give a design .FCStd or an output folder of "
                              "wirewb planar or wirewb tune" % source)
        report = _read_json(report_path)
        if "tuned_points" in report:
            count = human_bending_pdf(report, _tune_program(folder, report), args.out, args.paper, args.name)
            kind = "human-bending sheet"
        elif "assembly_order" in report:
            count = assembly_pdf(folder, args.out, args.paper, args.name, progress_printer("instructions"))
            kind = "assembly booklet"
        else:
            raise WireWBError("%s is neither a planar report (assembly_order) nor a tune report "
                              "(tuned_points)" % report_path)
    print("instructions: %s, %d pages (%s) -> %s" % (kind, count, args.paper, args.out))


def demo_stage(out_dir, results):
    """Demo: the example's assembly booklet (with the fitted wires' programs) as PDF and as
    TechDraw pages in its design; the human-bending sheet when a tune stage ran before."""
    folder = os.path.dirname(results["planar"]["report"])
    booklet = os.path.join(folder, "assembly.pdf")
    count = assembly_pdf(folder, booklet, name="blob")
    design = results["planar"]["design"]
    document_pdf(design, os.path.join(folder, "assembly-from-design.pdf"), name="blob", techdraw=True)
    print("  assembly booklet: %d pages -> %s; the same as TechDraw pages in %s" % (count, booklet, design))
    made = {"assembly_pdf": booklet, "pages": count, "techdraw_design": design}
    tune = results.get("tune")
    if tune and tune.get("report") and tune.get("program"):
        sheet = os.path.join(os.path.dirname(tune["report"]), "human-bending.pdf")
        made["human_bending_pdf"] = sheet
        made["human_bending_pages"] = human_bending_pdf(tune["report"], tune["program"], sheet)
        print("  human-bending sheet: %d pages -> %s" % (made["human_bending_pages"], sheet))
    results["instructions"] = made
