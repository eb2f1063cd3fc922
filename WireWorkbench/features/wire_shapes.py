"""Wires: the result of "Make wires" (Miguel et al. 2016, sections 4.3 and 4.4) in the document.

A one-shot computation after "Solve layering and assembly", like the layering
itself: a Wires group (verdict, gravity factor, margin, machine) holding per
wire its TargetShape and RestShape objects.  The target shape carries its
constraint activity (bend points at alpha_max, contact constraints at their
bound, the paper's Fig. 8) as marked vertices; the rest shape, laid in the
wire's plane from the cut, carries the cut as a property (CutArcLength):
change it and make the wires again to move the cut.  Inactive crossings are
listed with what the builder must do there (keep the wires apart).
"""

import FreeCAD as App
import Part

from ..cad import convert
from ..errors import WireWBError
from .assembly import Assembly, remove_result_groups, show_target_shapes
from ..progress import progress_part
from .base import BaseProxy, add_property, attach_view_provider, is_type, progress_or_panel
from .structure import Crossing, contours_by_id, structure_data

WIRES_SHARE = 0.7   # about the part of Make wires before the machine-bending check (progress bar)


class WireSet(BaseProxy):
    TYPE = "WireWB::Wires"

    PROPERTIES = [  # (kind, name, tooltip, default)
        ("App::PropertyBool", "Stable",
         "Every step holds with the real pyramids, margin and gravity factor within bounds", False),
        ("App::PropertyFloat", "GravityFactor",
         "Largest multiple of its weight held under the preload, worst orientation", 0.0),
        ("App::PropertyFloat", "Margin",
         "Rigid test: how many times the load the contact forces must be (-1: infinite)", 0.0),
        ("App::PropertyString", "Machine", "Machine profile", ""),
        ("App::PropertyFloat", "TorqueFraction", "t_max as a fraction of the plastic limit", 0.6),
        ("App::PropertyStringList", "Report", "Verdict, reasons, notes", []),
    ]

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyLink", "Structure", "Wires", "The structure these wires make")
        for kind, name, tooltip, default in self.PROPERTIES:
            add_property(obj, kind, name, "Wires", tooltip, default, read_only=True)


class WireShape(BaseProxy):
    """A target or rest polyline of one wire; Marks: the vertices where constraints are active."""
    TYPE = "WireWB::WireShape"

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyLink", "Contour", "Wire", "The contour this wire makes")
        add_property(obj, "App::PropertyString", "Kind", "Wire", "Target or Rest", "Target", read_only=True)
        add_property(obj, "App::PropertyVectorList", "Points", "Wire", "Polyline points", read_only=True)
        add_property(obj, "App::PropertyBool", "Closed", "Wire", "", True, read_only=True)
        add_property(obj, "App::PropertyIntegerList", "ActiveBends", "Constraints",
                     "Vertices bent at alpha_max", [], read_only=True)
        add_property(obj, "App::PropertyStringList", "ActiveContacts", "Constraints",
                     "Contact constraints at their bound: crossing, edge", [], read_only=True)
        add_property(obj, "App::PropertyVectorList", "Marks", "Constraints",
                     "Points where a constraint is active", [], read_only=True)
        add_property(obj, "App::PropertyFloat", "MaxDeviation", "Wire", "mm from the input contour", 0.0,
                     read_only=True)
        add_property(obj, "App::PropertyFloat", "MaxRestAngle", "Wire", "deg", 0.0, read_only=True)
        add_property(obj, "App::PropertyFloat", "CutGap", "Wire",
                     "mm between the free rest shape's ends", 0.0, read_only=True)
        add_property(obj, "App::PropertyFloat", "CutArcLength", "Wire",
                     "Where the closed wire is cut (mm along the target from its first point); "
                     "change it and make the wires again", -1.0)
        add_property(obj, "App::PropertyFloat", "ChosenCut", "Wire",
                     "The cut the wires stage chose itself (its default, or moved to repair the rest "
                     "shape); -1 when CutArcLength was set by the user", -1.0, read_only=True)
        add_property(obj, "App::PropertyString", "Refused", "Wire",
                     "Why no bend program is made for this wire (empty: it is made)", "", read_only=True)

    def execute(self, obj):
        wire = convert.polyline_wire(convert.vectors_to_array(obj.Points), obj.Closed)
        marks = [Part.Vertex(p) for p in obj.Marks]
        # Part.Compound: FreeCAD 1.0.0 crashes in Part.makeCompound given a vertex beside a wire
        obj.Shape = Part.Compound([wire] + marks) if marks else wire


def _layering_of_document(structure_group, data):
    """The LayeringResult the document holds (crossing configurations, the Assembly's order)."""
    from ..planar.layering import CrossingDecision, LayeringResult
    doc = structure_group.Document
    assemblies = [o for o in doc.Objects if is_type(o, Assembly.TYPE) and o.Structure == structure_group]
    if not assemblies or not assemblies[0].Stable:
        raise WireWBError("solve the layering first: 'Make wires' needs a stable assembly order")
    by_label = {c.Label: cid for cid, c in contours_by_id(structure_group).items()}
    layered = {o.CrossingId: o for o in structure_group.Group
               if is_type(o, Crossing.TYPE) and getattr(o, "Configuration", "")}
    decisions = []
    for crossing in data.crossings:
        match = layered.get(crossing.id)
        if match is None:
            raise WireWBError("crossing %s has no layering; solve the layering again" % crossing.id)
        configuration = match.Configuration if match.Configuration in ("null", "a-over-b", "b-over-a") else "null"
        top = match.Top.ContourId if match.Top is not None else None
        decisions.append(CrossingDecision(crossing.id, tuple(crossing.contours), list(crossing.point),
                                          configuration, top, float(match.Deviation), match.Modification))
    order = [by_label[label] for label in assemblies[0].Order]
    return LayeringResult(True, order, decisions, data, [], {}, {}, {}), assemblies[0]


def previous_cuts(doc, structure_group):
    """{ContourId: CutArcLength} the user set on the rest shapes of the last run: cuts the
    wires stage chose itself (ChosenCut, unchanged since) are chosen again, so a default cut
    is still moved to repair a rest shape when the wires are made again."""
    cuts = {}
    for obj in doc.Objects:
        if is_type(obj, WireShape.TYPE) and obj.Kind == "Rest" and obj.Contour is not None \
                and obj.CutArcLength >= 0 and obj.Contour in structure_group.Contours:
            chosen = obj.ChosenCut     # -1 in documents made before it (ensure_properties): the user's
            if chosen < 0 or abs(obj.CutArcLength - chosen) > 1e-6:
                cuts[obj.Contour.ContourId] = float(obj.CutArcLength)
    return cuts


def make_wires_in_document(structure_group, machine_name, torque_fraction, progress=None):
    """Target and rest shapes of a layered Structure group, written into the document."""
    from ..planar import contact
    from ..planar.made_wires import build_wires, report_entries
    from ..profiles import load_machine, load_material
    from ..tuneit.planar_wires import machine_bending_of
    progress = progress_or_panel(progress)
    doc = structure_group.Document
    data = structure_data(structure_group)
    layered, assembly = _layering_of_document(structure_group, data)
    material, machine = load_material(assembly.Material or "steel-3mm"), load_machine(machine_name)
    cuts = previous_cuts(doc, structure_group)
    result = build_wires(data, layered, material, machine, float(assembly.Friction),
                         contact.default_window_mm(material), torque_fraction, cuts,
                         progress=progress_part(progress, 0.0, WIRES_SHARE))
    keys = report_entries(result, layered, material)
    machine_bending_of(keys, result, machine, material, progress_part(progress, WIRES_SHARE, 1.0))
    group = write_wires(structure_group, assembly, result, keys, machine.name, torque_fraction)
    doc.recompute()
    return group


def write_wires(structure_group, assembly, result, keys, machine_name, torque_fraction):
    """The Wires group of a made_wires.WiresResult (report keys `keys`), replacing the last
    one; the assembly steps show the target shapes."""
    doc = structure_group.Document
    remove_result_groups(doc, structure_group, WireSet.TYPE)
    group = doc.addObject("App::DocumentObjectGroupPython", "Wires")
    WireSet(group)
    group.Structure = structure_group
    group.Stable = bool(result.stable)
    group.GravityFactor = float(keys["gravity_factor"])
    group.Margin = float(keys["margin"]) if keys["margin"] is not None else -1.0
    group.Machine, group.TorqueFraction = machine_name, float(torque_fraction)
    group.Report = _summary(keys, result)
    attach_view_provider(group, "ViewProviderWires")
    by_id = contours_by_id(structure_group)
    for entry in keys["wires"]:
        contour = by_id[entry["id"]]
        shape, rest = result.shapes[entry["id"]], result.rests[entry["id"]]
        target = _wire_object(doc, group, contour, "Target", shape.points, shape.closed)
        target.ActiveBends = [int(v) for v in shape.active_bends]
        target.ActiveContacts = ["%d %s" % (k, side) for k, side in shape.active_contacts]
        marked = set(shape.active_bends) | {shape.vertex_of_crossing[k] for k, _ in shape.active_contacts}
        target.Marks = [App.Vector(*shape.points[v]) for v in sorted(marked)]
        target.MaxDeviation = float(entry["max_deviation"])
        rest_points = shape.frame.to_3d(rest.rest)
        item = _wire_object(doc, group, contour, "Rest", rest_points, False)
        item.MaxRestAngle, item.CutGap = float(entry["max_rest_angle"]), float(entry["cut_gap"])
        item.CutArcLength = float(entry["cut"]["arclength"]) if entry["cut"] else -1.0
        item.ChosenCut = -1.0 if not entry["cut"] or entry["cut"]["given"] else item.CutArcLength
        if entry.get("refused"):      # no bend program is made for it: say so where it is seen
            item.Refused = entry["refused"]
            item.Label = "%s (refused)" % item.Label
    show_target_shapes(assembly, result.shapes)
    return group


def _wire_object(doc, group, contour, kind, points, closed):
    item = doc.addObject("Part::FeaturePython", "%sShape" % kind)
    WireShape(item)
    item.Contour, item.Kind = contour, kind
    item.Points = [App.Vector(*p) for p in points]
    item.Closed = bool(closed)
    item.Label = "%s shape: %s" % (kind, contour.Label)
    attach_view_provider(item, "ViewProviderWireShape")
    group.addObject(item)
    return item


def _summary(keys, result):
    margin = keys["margin"]
    lines = ["%s; gravity factor %.2f in the worst orientation; rigid margin %s"
             % ("the wires hold" if result.stable else "the wires do NOT hold", keys["gravity_factor"],
                "infinite" if margin is None else "%.3g" % margin)]
    lines += ["not stable: %s" % reason for reason in result.reasons]
    lines += ["note: %s" % change["reason"] for change in result.inactivated]
    lines += ["crossing %d: inactive, the two wires must not touch here" % c["crossing"]
              for c in keys["contacts"] if not c["active"]]
    lines += ["REPAIRED: %s" % entry["repaired"] for entry in keys["wires"] if entry.get("repaired")]
    lines += ["REFUSED: %s" % entry["refused"] for entry in keys["wires"] if entry.get("refused")]
    from ..planar.report import machine_bending_lines
    return lines + machine_bending_lines(keys)
