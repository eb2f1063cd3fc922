"""Assembly: the result of "Solve layering and assembly" (Miguel et al. 2016, section 4.2).

The solve is a one-shot computation, like a FEM solver run: its results are
written into the document as properties of the Crossing objects (which wire
is on top, configuration, active, modification) and as an Assembly group with
one AssemblyStep per wire, in insertion order, holding the wire with the
chosen contact pyramids realized.  Solving again replaces them.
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
                     "The wire with its contact pyramids realized", read_only=True)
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
    for obj in list(doc.Objects):
        if is_type(obj, Assembly.TYPE) and obj.Structure == structure_group:
            for step in list(obj.Group):
                doc.removeObject(step.Name)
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
    for step, contour_id in enumerate(order, start=1):
        realized = result.structure.contour(contour_id)
        item = doc.addObject("Part::FeaturePython", "AssemblyStep")
        AssemblyStep(item)
        item.Contour = by_id[contour_id]
        item.Step, item.StepCount = step, len(order)
        item.Points = [App.Vector(*p) for p in realized.points]
        item.Closed = bool(realized.closed)
        item.Label = "Step %d: %s" % (step, by_id[contour_id].Label)
        attach_view_provider(item, "ViewProviderAssemblyStep")
        assembly.addObject(item)
    return assembly


def label_of(by_id):
    """name(contour id) for report_lines: the contour objects' labels."""
    return lambda contour_id: by_id[contour_id].Label if contour_id in by_id else "contour %d" % contour_id
