"""Instructions from a design document: the assembly booklet's data read from the Assembly
group and the Crossing objects (what "Solve layering and assembly" wrote), and the booklet
added to the document as TechDraw pages; the human-bending sheet of a wire whose bend program
has tuned points (a BendProgram JSON property), the same way."""
import json

from ..cad.techdraw_pages import add_pages
from ..errors import WireWBError
from ..fabrication import bend_program
from ..instructions.booklet import assembly_pages, booklet_data
from ..instructions.human_bending import human_bending_pages
from .assembly import Assembly, AssemblyStep
from ..progress import progress_part
from .base import is_type, progress_or_panel
from .slice_plane import plane_of
from .structure import Crossing

GROUP_NAME = "AssemblyInstructions"
HUMAN_BENDING_GROUP = "HumanBending"


def design_name(doc):
    """The source shape's label, else the document's."""
    for obj in doc.Objects:
        if obj.isDerivedFrom("Mesh::Feature") or (obj.TypeId == "Part::Feature" and obj.Label):
            return obj.Label
    return doc.Label


def assembly_of(doc):
    assemblies = [o for o in doc.Objects if is_type(o, Assembly.TYPE)]
    if not assemblies:
        raise WireWBError("%s has no assembly: run Solve layering and assembly (or wirewb planar) "
                          "first" % doc.Label)
    return assemblies[-1]


def booklet_source(doc):
    """(report, structure_json) dicts in the formats of `wirewb planar`, read from the document."""
    assembly = assembly_of(doc)
    steps = sorted((o for o in assembly.Group if is_type(o, AssemblyStep.TYPE)), key=lambda o: o.Step)
    if not steps:
        raise WireWBError("%s has no assembly steps: solve the layering again" % assembly.Label)
    contours = []
    for step in steps:
        plane = plane_of(step.Contour.SlicePlane)
        contours.append({"id": step.Contour.ContourId, "closed": bool(step.Closed),
                         "plane": plane.to_json(), "points": [tuple(p) for p in step.Points]})
    placed = {c["id"] for c in contours}
    crossings = []
    for obj in doc.Objects:
        if not is_type(obj, Crossing.TYPE) or obj.ContourA is None or obj.ContourB is None:
            continue
        pair = sorted((obj.ContourA.ContourId, obj.ContourB.ContourId))
        if not set(pair) <= placed or getattr(obj, "Configuration", "") == "excluded":
            continue
        top = getattr(obj, "Top", None)
        crossings.append({"contours": pair, "point": tuple(obj.Point),
                          "top": top.ContourId if top is not None else None,
                          "active": bool(getattr(obj, "Active", False))})
    report = {"stable": bool(assembly.Stable), "assembly_order": [c["id"] for c in contours],
              "crossings": crossings, "material": {"name": assembly.Material}}
    return report, {"contours": contours}


def make_instructions(doc, paper="a4", programs=None, progress=None, name=None, pdf=None):
    """The booklet's pages from the document, added as TechDraw pages; returns (pages, group).

    programs: {wire id: BendProgram} for the templates (None: the layered wires).
    pdf: a path to write the pages to as well, once they are in the document."""
    report, structure = booklet_source(doc)
    progress = progress_or_panel(progress)
    pages = assembly_pages(booklet_data(report, structure, programs, name or design_name(doc)), paper,
                           progress_part(progress, 0.0, 0.5 if pdf else 1.0))
    group = add_pages(doc, pages, GROUP_NAME, "Assembly instructions")
    doc.recompute()
    _write_pdf_if_asked(pages, pdf, "%s: assembly" % doc.Label, progress)
    return pages, group


def _write_pdf_if_asked(pages, pdf, title, progress):
    """The second half of the progress; a failure leaves the caller's transaction to undo the pages."""
    if pdf:
        from ..instructions.render_pdf import write_pdf
        write_pdf(pages, pdf, title, progress_part(progress, 0.5, 1.0))


def tuned_program(obj):
    """The BendProgram of an object with a BendProgram JSON property, when it has tuned points."""
    text = getattr(obj, "BendProgram", "")
    if not text:
        return None
    try:
        program = bend_program.from_json(json.loads(text), source=obj.Label)
    except (ValueError, WireWBError):   # not JSON, or not a bend program: no sheet to make
        return None
    return program if program.tuned else None


def make_human_bending(obj, paper="a4", progress=None, pdf=None):
    """The human-bending sheet of a wire with tuned points, added as TechDraw pages (and
    written to `pdf` when given); returns (pages, group)."""
    program = tuned_program(obj)
    if program is None:
        raise WireWBError("%s has no tuned points: there is nothing to bend by hand" % obj.Label)
    progress = progress_or_panel(progress)
    pages = human_bending_pages(None, program, paper, obj.Label, progress_part(progress, 0.0, 0.5 if pdf else 1.0))
    group = add_pages(obj.Document, pages, HUMAN_BENDING_GROUP + obj.Name, "Human bending %s" % obj.Label)
    obj.Document.recompute()
    _write_pdf_if_asked(pages, pdf, "%s: human bending" % obj.Label, progress)
    return pages, group
