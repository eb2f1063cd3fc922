"""A failed operation leaves no transaction open: the undo list does not gain it and the next
edit is an undo step of its own (FreeCAD opens a document's transaction only at its first change)."""
import pytest

from WireWorkbench.errors import WireWBError
from WireWorkbench.geometry.planes import parse_plane


def _planes(doc, mesh, texts):
    from WireWorkbench.features import operations
    return operations.in_transaction(
        doc, "Add planes", lambda d: [operations.add_slice_plane(mesh, parse_plane(t)) for t in texts])


def _resize(doc, plane, size):
    from WireWorkbench.features.operations import in_transaction

    def work(d):
        plane.Size = size
        d.recompute()
    in_transaction(doc, "Resize", work)


@pytest.mark.parametrize("texts, message", [
    (("z=40", "z=40"), "coincide"),          # refused before anything changes
    (("z=40", "z=400"), "misses the shape"),  # refused after the first plane's contours were made
])
def test_a_failed_extraction_is_not_an_undo_step_and_the_next_edit_is_its_own(document, freecad,
                                                                               texts, message):
    from WireWorkbench.features import operations
    doc, mesh = document
    planes = _planes(doc, mesh, texts)
    names = [o.Name for o in doc.Objects]
    with pytest.raises(WireWBError, match=message):
        operations.in_transaction(doc, "Extract contours", lambda d: operations.extract_contours(planes))
    assert [o.Name for o in doc.Objects] == names
    assert doc.UndoNames == ["Add planes"] and not doc.HasPendingTransaction
    assert freecad.getActiveTransaction() is None
    size = float(planes[0].Size)
    _resize(doc, planes[0], 50.0)
    assert doc.UndoNames == ["Resize", "Add planes"]
    doc.undo()
    assert float(planes[0].Size) == pytest.approx(size)
    assert [o.Name for o in doc.Objects] == names
    doc.undo()
    assert [o.Name for o in doc.Objects] == [mesh.Name]


def test_a_step_that_changed_nothing_does_not_swallow_the_next_edit(document, freecad):
    from WireWorkbench.features.operations import in_transaction
    doc, mesh = document
    planes = _planes(doc, mesh, ["z=40"])
    in_transaction(doc, "Nothing to do", lambda d: None)
    assert freecad.getActiveTransaction() is None
    _resize(doc, planes[0], 50.0)
    assert doc.UndoNames == ["Resize", "Add planes"]


def test_a_failed_solve_is_not_an_undo_step(document, freecad):
    from WireWorkbench.features import operations
    doc, mesh = document
    planes = _planes(doc, mesh, ["z=40", "x=0", "z=65"])
    structure = operations.in_transaction(doc, "Extract contours",
                                          lambda d: operations.extract_contours(planes, 4.0))[1]
    with pytest.raises(WireWBError, match="no stable order found"):
        operations.in_transaction(doc, "Solve layering and assembly",
                                  lambda d: operations.solve_layering_in_document(structure, "steel-3mm"))
    assert doc.UndoNames == ["Extract contours", "Add planes"]
    assert freecad.getActiveTransaction() is None
    _resize(doc, planes[0], 50.0)
    assert doc.UndoNames[:2] == ["Resize", "Extract contours"]
