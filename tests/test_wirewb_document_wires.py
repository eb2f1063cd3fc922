"""Make wires in a document: target and rest shapes under each wire, constraint marks, the cut
as a property, undo, and failures that leave the document as it was."""
import pytest

from WireWorkbench.errors import WireWBError
from WireWorkbench.geometry.planes import parse_plane

PLANES = ["z=40", "x=0", "y=0", "origin=25,0,40 normal=1,0,0.4"]


def _layered(doc, mesh):
    from WireWorkbench.features import operations
    plane_objs = [operations.add_slice_plane(mesh, parse_plane(t)) for t in PLANES]
    structure = operations.extract_contours(plane_objs, 4.0)[1]
    operations.in_transaction(doc, "Solve layering and assembly",
                              lambda d: operations.solve_layering_in_document(structure, "steel-3mm"))
    return structure


def test_wires_appear_under_the_structure_with_their_constraints_and_cut(document):
    from WireWorkbench.features.operations import in_transaction
    from WireWorkbench.features.wire_shapes import make_wires_in_document, previous_cuts
    doc, mesh = document
    structure = _layered(doc, mesh)
    count = len(doc.Objects)
    told = []
    wires = in_transaction(doc, "Make wires", lambda d: make_wires_in_document(
        structure, "diwire", 0.6, progress=lambda fraction, message: told.append((fraction, message)) or True))
    assert doc.UndoNames[0] == "Make wires"
    # one bar over the whole job: it never goes back, and the machine-bending check comes last
    fractions = [fraction for fraction, _ in told]
    assert fractions == sorted(fractions) and fractions[0] < 0.1 and 0.7 <= fractions[-1] <= 1.0
    checking = [fraction for fraction, message in told if message.startswith("machine bending")]
    assert checking and min(checking) >= 0.7
    kinds = sorted((o.Kind, o.Contour.Label) for o in wires.Group)
    assert kinds == sorted((k, c.Label) for k in ("Rest", "Target") for c in structure.Contours)
    # the 100 mm example is too small for 15 mm feeds: made, and said not to hold, with reasons
    assert not wires.Stable and wires.Report[0].startswith("the wires do NOT hold")
    assert any(line.startswith("note: ") for line in wires.Report)
    assert any("must not touch here" in line for line in wires.Report)
    targets = [o for o in wires.Group if o.Kind == "Target"]
    assert all(o.Shape.isValid() and o.Shape.Length > 100 for o in wires.Group)
    assert any(o.Marks for o in targets) and all(len(o.Marks) == len(o.Shape.Vertexes) - len(o.Points)
                                                 for o in targets if o.Marks)
    steps = {o.Contour.Name: o for o in doc.Objects if o.Name.startswith("AssemblyStep")}
    for target in targets:                           # the steps show the wires as made
        assert [tuple(p) for p in steps[target.Contour.Name].Points] == [tuple(p) for p in target.Points]
    rest = [o for o in wires.Group if o.Kind == "Rest"][0]
    old_cut, contour = rest.CutArcLength, rest.Contour
    assert old_cut >= 0 and rest.ChosenCut == old_cut
    # cuts the stage chose itself are chosen again (a default cut may still be moved to repair)
    assert previous_cuts(doc, structure) == {}
    rest.CutArcLength = old_cut + 60.0               # the user moves the cut and makes the wires again
    assert previous_cuts(doc, structure) == {contour.ContourId: old_cut + 60.0}
    again = in_transaction(doc, "Make wires", lambda d: make_wires_in_document(structure, "diwire", 0.6))
    moved = [o for o in again.Group if o.Kind == "Rest" and o.Contour == contour][0]
    assert abs(moved.CutArcLength - (old_cut + 60.0)) < 20.0 and moved.CutArcLength != old_cut
    assert moved.ChosenCut == -1.0 and contour.ContourId in previous_cuts(doc, structure)   # the user's, kept
    doc.undo()
    doc.undo()
    assert len(doc.Objects) == count


def test_make_wires_needs_a_layering_and_a_known_machine(document):
    from WireWorkbench.features import operations
    from WireWorkbench.features.wire_shapes import make_wires_in_document
    doc, mesh = document
    plane_objs = [operations.add_slice_plane(mesh, parse_plane(t)) for t in PLANES]
    structure = operations.extract_contours(plane_objs, 4.0)[1]
    names = [o.Name for o in doc.Objects]
    with pytest.raises(WireWBError, match="solve the layering first"):
        operations.in_transaction(doc, "Make wires", lambda d: make_wires_in_document(structure, "diwire", 0.6))
    operations.in_transaction(doc, "Solve layering and assembly",
                              lambda d: operations.solve_layering_in_document(structure, "steel-3mm"))
    names = [o.Name for o in doc.Objects]
    with pytest.raises(WireWBError, match="unknown machine profile"):
        operations.in_transaction(doc, "Make wires", lambda d: make_wires_in_document(structure, "nosuch", 0.6))
    with pytest.raises(WireWBError, match="cancelled"):
        operations.in_transaction(doc, "Make wires", lambda d: make_wires_in_document(
            structure, "diwire", 0.6, progress=lambda fraction, message: False))
    assert [o.Name for o in doc.Objects] == names


def test_stop_inside_the_preload_rounds_leaves_the_document_as_it_was(document):
    # the preload and its gravity cases are hundreds of LPs (about 20 s on Table 2's Chair):
    # Stop is asked before every one of them, not only between the stages
    from WireWorkbench.features import operations
    from WireWorkbench.features.wire_shapes import make_wires_in_document
    doc, mesh = document
    structure = _layered(doc, mesh)
    names, seen = [o.Name for o in doc.Objects], []

    def stop_at_third_lp(fraction, message):
        seen.append((fraction, message))
        return "(LP 3)" not in message
    with pytest.raises(WireWBError, match="cancelled; nothing was changed"):
        operations.in_transaction(doc, "Make wires", lambda d: make_wires_in_document(
            structure, "diwire", 0.6, progress=stop_at_third_lp))
    assert [m for _, m in seen[-3:]] == ["preload of the contacts (LP %d)" % k for k in (1, 2, 3)]
    assert not any("rest shapes" in m for _, m in seen)
    assert [o.Name for o in doc.Objects] == names


def test_make_wires_runs_the_machine_bending_check_and_stop_keeps_the_document(document):
    """As `wirewb planar` does: each made wire played on the machine, its verdict in the Wires
    group's Report; Stop during that check changes nothing."""
    from WireWorkbench.features import operations
    from WireWorkbench.features.wire_shapes import make_wires_in_document
    doc, mesh = document
    structure = _layered(doc, mesh)
    names, seen = [o.Name for o in doc.Objects], []

    def stop_in_the_check(fraction, message):
        seen.append(message)
        return not message.startswith("machine bending")
    with pytest.raises(WireWBError, match="machine-bending check was stopped; nothing was changed"):
        operations.in_transaction(doc, "Make wires", lambda d: make_wires_in_document(
            structure, "diwire", 0.6, progress=stop_in_the_check))
    assert seen[-1].startswith("machine bending of wire ")
    assert [o.Name for o in doc.Objects] == names
    wires = operations.in_transaction(doc, "Make wires", lambda d: make_wires_in_document(structure, "diwire", 0.6))
    verdicts = [line for line in wires.Report if " on diwire: " in line]
    refused = sum(1 for line in wires.Report if line.startswith("REFUSED"))
    assert len(verdicts) == len(structure.Contours) - refused and verdicts
    assert all("made as designed" in line or "tune" in line or "CANNOT" in line for line in verdicts)
    assert sorted(line.split(" on ")[0] for line in verdicts) == sorted(
        "contour %d" % c.ContourId for c in structure.Contours)[:len(verdicts)]
