"""Solve layering and assembly in a document: results on the crossings, an ordered Assembly,
undo, and failures that leave the document as it was."""
import pytest

from WireWorkbench.errors import WireWBError
from WireWorkbench.geometry.planes import parse_plane


def _structure(doc, mesh, planes):
    from WireWorkbench.features import operations
    plane_objs = [operations.add_slice_plane(mesh, parse_plane(t)) for t in planes]
    return operations.extract_contours(plane_objs, 4.0)[1]


def test_stable_layering_fills_crossings_and_assembly(document):
    from WireWorkbench.features.operations import in_transaction, solve_layering_in_document
    doc, mesh = document
    structure = _structure(doc, mesh, ["z=40", "x=0", "y=0", "origin=25,0,40 normal=1,0,0.4"])
    assembly = in_transaction(doc, "Solve layering and assembly",
                              lambda d: solve_layering_in_document(structure, "steel-3mm"))
    assert assembly.Stable and len(assembly.Group) == 4
    assert sorted(assembly.Order) == sorted(c.Label for c in structure.Contours)
    assert [s.Step for s in assembly.Group] == [1, 2, 3, 4]
    for crossing in structure.Group:
        assert crossing.Configuration in ("null", "a-over-b", "b-over-a")
        assert crossing.Active == (crossing.Top is not None)
        if crossing.Active:
            assert crossing.Top in (crossing.ContourA, crossing.ContourB)
    assert "stable; insert in this order" in assembly.Report[0]
    assert doc.UndoNames[0] == "Solve layering and assembly"
    count = len(doc.Objects)
    doc.undo()
    assert len(doc.Objects) == count - 5     # the Assembly and its four steps


def test_no_stable_order_says_why_and_changes_nothing(document):
    from WireWorkbench.features.operations import in_transaction, solve_layering_in_document
    doc, mesh = document
    # the second horizontal contour meets only the vertical one, at two points: it can turn freely
    structure = _structure(doc, mesh, ["z=40", "x=0", "z=65"])
    names = [o.Name for o in doc.Objects]
    with pytest.raises(WireWBError, match="no stable order found") as error:
        in_transaction(doc, "Solve layering and assembly",
                       lambda d: solve_layering_in_document(structure, "steel-3mm"))
    assert "blocking" in str(error.value) and "another plane" in str(error.value)
    assert [o.Name for o in doc.Objects] == names


def test_cancelling_changes_nothing(document):
    from WireWorkbench.features.operations import in_transaction, solve_layering_in_document
    doc, mesh = document
    structure = _structure(doc, mesh, ["z=40", "x=0", "y=0"])
    names = [o.Name for o in doc.Objects]
    with pytest.raises(WireWBError, match="cancelled"):
        in_transaction(doc, "Solve", lambda d: solve_layering_in_document(
            structure, "steel-3mm", progress=lambda fraction, message: False))
    assert [o.Name for o in doc.Objects] == names
    with pytest.raises(WireWBError, match="friction coefficient must not be negative"):
        solve_layering_in_document(structure, "steel-3mm", friction=-1)


def test_left_out_contour_keeps_ids_and_labels_in_the_results(document):
    from WireWorkbench.features.operations import in_transaction, solve_layering_in_document
    doc, mesh = document
    structure = _structure(doc, mesh, ["z=40", "x=0", "y=0", "origin=25,0,40 normal=1,0,0.4"])
    first = in_transaction(doc, "Solve", lambda d: solve_layering_in_document(structure, "steel-3mm"))
    assert first.Stable
    structure.Contours[1].Included = False          # leave Contour 2 out and solve again
    doc.recompute()
    again = in_transaction(doc, "Solve", lambda d: solve_layering_in_document(structure, "steel-3mm"))
    assert "Contour 2" not in again.Order and len(again.Group) == 3
    for crossing in structure.Group:
        ids = {crossing.ContourA.ContourId, crossing.ContourB.ContourId}
        if 2 in ids:
            assert (crossing.Configuration, crossing.Modification, crossing.Deviation) == ("excluded", "", 0.0)
        for number in (int(word) for word in crossing.Modification.replace(";", " ").split() if word.isdigit()):
            assert number in ids        # "invert bisector of contour N" names one of its own contours


def test_the_largest_stable_subset_can_be_accepted(document):
    from WireWorkbench.features.operations import in_transaction, solve_layering_in_document
    doc, mesh = document
    # as above: the horizontal contours 1 and 3 each meet only the vertical one, so no three
    # stand, but either horizontal one stands with the vertical one as the root pair
    structure = _structure(doc, mesh, ["z=40", "x=0", "z=65"])
    assembly = in_transaction(doc, "Solve", lambda d: solve_layering_in_document(
        structure, "steel-3mm", largest_stable=True))
    assert assembly.Stable and len(assembly.Group) == 2
    left_out = [c.Label for c in structure.Contours if not c.Included]
    assert left_out in (["Contour 1"], ["Contour 3"]) and "Contour 2" in assembly.Order
    assert left_out[0] not in assembly.Order
    doc.undo()                                  # one step: the subset choice goes with the result
    assert all(c.Included for c in structure.Contours)
