"""What the slicing commands do to a document, without any GUI (scripts, CLI, tests).

Callers wrap these in a transaction; on a WireWBError they abort it, so a
failed command leaves the document as it was.
"""
import FreeCAD as App

from ..cad import convert
from ..errors import WireWBError
from .base import is_type, progress_or_panel
from .contour import make_contour
from .sections import make_sections, sections_result
from .slice_plane import SlicePlane, make_slice_plane
from .structure import contours_by_id, make_structure


def in_transaction(doc, title, work):
    """Run work(doc) as one undoable step; on any failure undo it and re-raise."""
    if not doc.UndoMode:   # documents made by scripts start without undo, so nothing could be undone
        doc.UndoMode = 1
    doc.openTransaction(title)
    try:
        result = work(doc)
    except BaseException:
        close_transaction(doc, abort=True)
        doc.recompute()   # after the abort: nothing it changes is recorded
        raise
    close_transaction(doc, abort=False)
    return result


def close_transaction(doc, abort):
    """End the document's transaction and the application's active one.

    FreeCAD opens a document's transaction lazily, at its first change; a step
    that changed nothing leaves the application's transaction active, and the
    next edit (or an abort handler's recompute) would be recorded under its name.
    """
    if abort:
        doc.abortTransaction()
    else:
        doc.commitTransaction()
    App.closeActiveTransaction(abort)


def remove_crossings_of(contour):
    """Delete the crossings a contour takes part in (before the contour itself is deleted)."""
    for crossing in list(contour.InList):
        if contour in (getattr(crossing, "ContourA", None), getattr(crossing, "ContourB", None)):
            contour.Document.removeObject(crossing.Name)


def is_sliceable(obj):
    if obj.isDerivedFrom("Mesh::Feature"):
        return obj.Mesh.CountFacets > 0
    shape = getattr(obj, "Shape", None)
    return (shape is not None and not shape.isNull() and bool(shape.Faces)
            and not is_type(obj, SlicePlane.TYPE))


def add_slice_plane(source, plane=None):
    """A SlicePlane through the source's centre (or at the given Plane)."""
    if source is None or not is_sliceable(source):
        raise WireWBError("select a mesh or a solid to slice (got %s)"
                          % (source.Label if source is not None else "nothing"))
    placement = convert.plane_placement(plane) if plane is not None else None
    return make_slice_plane(source, placement)


def planes_of_source(doc, source):
    return [o for o in doc.Objects if is_type(o, SlicePlane.TYPE) and o.Source == source]


def extract_contours(plane_objs, spacing=0.0):
    """A Sections object for the planes, one Contour per contour it finds, and a Structure
    with their crossings.

    Returns (contours, structure or None when there are fewer than two contours, warnings).
    """
    if not plane_objs:
        raise WireWBError("select slice planes (or the shape they cut); add one with 'Add slice plane'")
    sources = {p.Source.Name: p.Source for p in plane_objs if p.Source is not None}
    if len(sources) != 1:
        raise WireWBError("the selected planes must all cut one shape (they cut %d)" % len(sources))
    source = next(iter(sources.values()))
    # new planes and sources recompute first, so the sections computed now stay valid
    source.Document.recompute()
    sections = make_sections(source, plane_objs)
    result = sections_result(sections)
    contours = [make_contour(sections, plane_objs[result.plane_of_contour[c.id]], c.id, spacing)
                for c in result.structure.contours]
    warnings = list(result.warnings)
    doc = source.Document
    for plane_obj in plane_objs:   # the contours show where they are (also in designs written headless)
        plane_obj.Visibility = False
    doc.recompute()
    structure = make_structure(doc, contours) if len(contours) >= 2 else None
    if structure is not None:
        doc.recompute()
    return contours, structure, warnings


def layer_structure_group(structure_group, material_name, friction=None, progress=None, max_lps=None,
                          largest_stable=False):
    """(LayeringResult, planar report, Material, friction) of a Structure group's included
    contours; the document is not changed.  largest_stable: without a stable order for
    all of them, the largest stable subset found (planar.subsets)."""
    from ..planar.layering import DEFAULT_MAX_LPS, Cancelled, solve_for_material
    from ..planar.report import planar_report
    from ..planar.subsets import largest_stable_report
    from ..profiles import load_material
    from .structure import structure_data
    material = load_material(material_name)
    if friction is not None and friction < 0:
        raise WireWBError("the friction coefficient must not be negative, got %g" % friction)
    data = structure_data(structure_group)
    try:
        result, friction, window_mm = solve_for_material(data, material, friction, progress=progress,
                                                         max_lps=max_lps or DEFAULT_MAX_LPS)
        if largest_stable and not result.stable:
            result, report = largest_stable_report(data, result, material, friction, window_mm, progress)
            return result, report, material, friction
    except Cancelled:
        raise WireWBError("the layering search was cancelled; the document is unchanged") from None
    return result, planar_report(result, material, friction, window_mm), material, friction


def solve_layering_in_document(structure_group, material_name, friction=None, progress=None, max_lps=None,
                               largest_stable=False):
    """Layering and assembly order of a Structure group (Miguel 4.2), written into the document.

    Raises WireWBError when the search is cancelled or finds no stable order
    (the message then gives the scale warning when it applies, the largest
    stable partial sequence, the blocking wires and what usually helps; its
    details the planar report's whole text); the caller's transaction undoes
    any change.  The Assembly's Report holds the report's text.
    largest_stable: instead of failing, leave out (Included = false) the contours
    the largest stable subset found does not keep, and write its result.
    """
    from ..planar.report import report_lines
    from .assembly import apply_layering, failure_summary, label_of
    progress = progress_or_panel(progress)
    result, report, material, friction = layer_structure_group(structure_group, material_name, friction,
                                                               progress, max_lps, largest_stable)
    if "largest_stable_subset" in report:
        left_out = set(report["largest_stable_subset"]["left_out"])
        for contour in structure_group.Contours:
            if contour.ContourId in left_out:
                contour.Included = False
    if not result.stable:   # the few things that matter; the whole report behind them
        by_id = contours_by_id(structure_group)
        raise WireWBError("\n".join(failure_summary(result, by_id, report["warnings"])),
                          details="\n".join(report_lines(report, label_of(by_id))))
    doc = structure_group.Document
    assembly = apply_layering(doc, structure_group, result, report, material.name, friction)
    doc.recompute()
    return assembly
