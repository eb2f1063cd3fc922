"""Assembly: the result of "Solve layering and assembly" (Miguel et al. 2016, section 4.2).

The solve is a one-shot computation, like a FEM solver run: its results are
written into the document as properties of the Crossing objects (which wire
is on top, configuration, active, modification) and as an Assembly group with
one AssemblyStep per wire, in insertion order, holding the wire as it will be
made: its target shape once the wires are made (Make wires, or the CLI's
wires stage), the input contour before.  Not the layering's own modification
of the wire (a V turned rigidly at each crossing), which the wires do not
have and which showed as saw teeth at the crossings.  Solving again replaces
them.
"""
import FreeCAD as App

from ..cad import convert
from ..planar.report import report_lines
from .base import BaseProxy, add_property, attach_view_provider, is_type
from .structure import Crossing, contours_by_id


class Assembly(BaseProxy):
    TYPE = "WireWB::Assembly"

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyLink", "Structure", "Assembly", "The structure this assembles")
        add_property(obj, "App::PropertyBool", "Stable", "Assembly",
                     "Every step of the order is stable", False, read_only=True)
        add_property(obj, "App::PropertyStringList", "Order", "Assembly",
                     "Contours in insertion order", [], read_only=True)
        add_property(obj, "App::PropertyString", "Material", "Assembly", "Wire material", "", read_only=True)
        add_property(obj, "App::PropertyFloat", "Friction", "Assembly", "Friction coefficient used", 0.0,
                     read_only=True)
        add_property(obj, "App::PropertyStringList", "Report", "Assembly", "Summary of the solve", [],
                     read_only=True)


class AssemblyStep(BaseProxy):
    TYPE = "WireWB::AssemblyStep"

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyLink", "Contour", "Step", "The contour inserted at this step")
        add_property(obj, "App::PropertyInteger", "Step", "Step", "Insertion step, from 1", 1, read_only=True)
        add_property(obj, "App::PropertyInteger", "StepCount", "Step", "Number of steps", 1, hidden=True)
        add_property(obj, "App::PropertyVectorList", "Points", "Step",
                     "The wire as it will be made: its target shape once made, else the contour",
                     read_only=True)
        add_property(obj, "App::PropertyBool", "Closed", "Step", "", True, read_only=True)

    def execute(self, obj):
        obj.Shape = convert.polyline_wire(convert.vectors_to_array(obj.Points), obj.Closed)


def ensure_crossing_result_properties(crossing):
    add_property(crossing, "App::PropertyLink", "Top", "Layering", "The contour lying on top (none: inactive)")
    add_property(crossing, "App::PropertyString", "Configuration", "Layering",
                 "null, or which pyramid the crossing uses", "", read_only=True)
    add_property(crossing, "App::PropertyBool", "Active", "Layering", "The contact carries force", False,
                 read_only=True)
    add_property(crossing, "App::PropertyString", "Modification", "Layering",
                 "Local change that realizes the pyramid (Fig. 6)", "", read_only=True)
    add_property(crossing, "App::PropertyFloat", "Deviation", "Layering", "e_c of eq. (2)", 0.0,
                 read_only=True)


def remove_assembly(doc, structure_group):
    remove_result_groups(doc, structure_group, Assembly.TYPE)


def remove_result_groups(doc, structure_group, type_name):
    """Delete a solver's result groups of this structure (and what they hold) before a new run."""
    for obj in list(doc.Objects):
        if is_type(obj, type_name) and obj.Structure == structure_group:
            for item in list(obj.Group):
                doc.removeObject(item.Name)
            doc.removeObject(obj.Name)


def apply_layering(doc, structure_group, result, report, material, friction):
    """Write a planar.layering.LayeringResult and its planar report into the document;
    returns the Assembly group.

    Contour ids of the result are the contours' ContourId (structure.contours_by_id),
    crossing ids the Crossing objects' CrossingId.
    """
    by_id = contours_by_id(structure_group)
    decisions = {d.id: d for d in result.crossings}
    for crossing in structure_group.Group:
        if not is_type(crossing, Crossing.TYPE):
            continue
        ensure_crossing_result_properties(crossing)
        pair = (crossing.ContourA, crossing.ContourB)
        decision = (decisions.get(crossing.CrossingId)
                    if all(c is not None and c.Included for c in pair) else None)
        if decision is None:   # a left-out contour, or a crossing the solver did not see
            crossing.Top, crossing.Configuration, crossing.Active = None, "excluded", False
            crossing.Modification, crossing.Deviation = "", 0.0
            continue
        crossing.Top = by_id[decision.top] if decision.top else None
        crossing.Configuration = decision.configuration
        crossing.Active = decision.active
        crossing.Modification = decision.modification
        crossing.Deviation = float(decision.deviation)
    remove_assembly(doc, structure_group)
    assembly = doc.addObject("App::DocumentObjectGroupPython", "Assembly")
    Assembly(assembly)
    assembly.Structure = structure_group
    assembly.Stable = bool(result.stable)
    order = result.assembly_order if result.stable else result.partial_order
    assembly.Order = [by_id[i].Label for i in order]
    assembly.Material = material
    assembly.Friction = float(friction)
    assembly.Report = report_lines(report, label_of(by_id))
    attach_view_provider(assembly, "ViewProviderAssembly")
    for contour in structure_group.Contours:   # the steps show them (also in designs written headless)
        contour.Visibility = False
    for step, contour_id in enumerate(order, start=1):
        contour = by_id[contour_id]
        item = doc.addObject("Part::FeaturePython", "AssemblyStep")
        AssemblyStep(item)
        item.Contour = contour
        item.Step, item.StepCount = step, len(order)
        item.Points, item.Closed = list(contour.Points), bool(contour.Closed)
        item.Label = "Step %d: %s" % (step, contour.Label)
        attach_view_provider(item, "ViewProviderAssemblyStep")
        assembly.addObject(item)
    return assembly


def show_target_shapes(assembly, shapes):
    """Each step's wire becomes its target shape ({ContourId: TargetShape})."""
    for item in assembly.Group:
        if is_type(item, AssemblyStep.TYPE) and item.Contour is not None and item.Contour.ContourId in shapes:
            shape = shapes[item.Contour.ContourId]
            item.Points = [App.Vector(*p) for p in shape.points]
            item.Closed = bool(shape.closed)


def label_of(by_id):
    """name(contour id) for report_lines: the contour objects' labels."""
    return lambda contour_id: by_id[contour_id].Label if contour_id in by_id else "contour %d" % contour_id


NAMES_SHOWN = 12   # a dialog names at most this many wires in one line


def failure_summary(result, by_id, warnings=()):
    """The few lines that say why no stable order exists (a dialog's text; the report has the rest).

    The scale warning first when it applies (often the real cause), the largest
    stable partial sequence, the blocking wires (those no crossing can hold in
    one line, not one line each) and the solver's closing advice.
    """
    label = label_of(by_id)

    def names(ids):
        shown = [label(i) for i in ids[:NAMES_SHOWN]]
        more = len(ids) - len(shown)
        return ", ".join(shown) + (" and %d more" % more if more > 0 else "")

    lines = ["no stable order found"] + list(warnings)
    partial = result.partial_order
    lines.append("largest stable partial sequence (%d of %d wires): %s"
                 % (len(partial), len(by_id), names(partial) if partial else "none"))
    unheld = list(result.unheld_wires)
    if unheld:
        lines.append("%d blocking wires cannot be held, each with fewer than 3 usable crossings with the wires "
                     "still standing (or all on one line): %s; add a plane whose contour crosses them, "
                     "or leave them out (Included = false)" % (len(unheld), names(unheld)))
    others = [i for i in result.blocking_wires if i not in unheld]
    if others:
        lines.append("%d more blocking wires found no stable place: %s" % (len(others), names(others)))
    lines.extend(result.advice[len(unheld):])   # the advice after its one line per unheld wire
    return lines
