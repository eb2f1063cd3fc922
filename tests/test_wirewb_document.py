"""Slicing in a FreeCAD document, headless: parametric recompute, save and reopen, undo."""
import numpy as np
import pytest

from WireWorkbench.errors import WireWBError
from WireWorkbench.geometry.planes import parse_plane

PLANES = ["z=40", "x=0", "origin=0,0,40 normal=0,1,0.3"]


def _slice(doc, mesh, spacing=0.0):
    from WireWorkbench.features import operations
    planes = [operations.add_slice_plane(mesh, parse_plane(t)) for t in PLANES]
    return planes, operations.extract_contours(planes, spacing)


def _snapshot(doc):
    contours = sorted((o.Label, tuple(map(tuple, np.round([(v.x, v.y, v.z) for v in o.Points], 9))))
                      for o in doc.Objects if o.Name.startswith("Contour"))
    crossings = sorted((o.Label, tuple(np.round(tuple(o.Point), 9))) for o in doc.Objects
                       if o.Name.startswith("Crossing"))
    return contours, crossings


def test_contours_and_crossings_in_the_document(document):
    doc, mesh = document
    planes, (contours, structure, warnings) = _slice(doc, mesh)
    assert len(contours) == 3 and warnings == []
    assert structure.CrossingCount == 6 and len(structure.Group) == 6
    for crossing in structure.Group:   # each crossing point is a vertex of both contours
        for contour in (crossing.ContourA, crossing.ContourB):
            gaps = [(v - crossing.Point).Length for v in contour.Points]
            assert min(gaps) < 1e-9


def test_spacing_resamples_and_keeps_crossings_exact(document):
    doc, mesh = document
    planes, (contours, structure, _) = _slice(doc, mesh, spacing=2.0)
    for contour in contours:
        pts = np.array([(v.x, v.y, v.z) for v in contour.Points])
        gaps = np.linalg.norm(np.diff(np.vstack([pts, pts[:1]]), axis=0), axis=1)
        assert gaps.max() <= 2.0 + 1e-9
    assert structure.CrossingCount == 6
    for crossing in structure.Group:
        for contour in (crossing.ContourA, crossing.ContourB):
            assert min((v - crossing.Point).Length for v in contour.Points) < 1e-9


def test_moving_a_plane_recomputes_contours_and_crossings(document, freecad):
    doc, mesh = document
    planes, (contours, structure, _) = _slice(doc, mesh)
    before = _snapshot(doc)
    planes[1].Placement = freecad.Placement(freecad.Vector(12, 0, 40), planes[1].Placement.Rotation)
    doc.recompute()
    after = _snapshot(doc)
    assert after != before
    for crossing in structure.Group:
        if planes[1] in (crossing.ContourA.SlicePlane, crossing.ContourB.SlicePlane):
            assert abs(crossing.Point.x - 12) < 1e-9


def test_save_close_reopen_recompute_gives_the_same_contours(document, freecad, tmp_path):
    doc, mesh = document
    _slice(doc, mesh, spacing=3.0)
    before = _snapshot(doc)
    path = str(tmp_path / "design.FCStd")
    doc.saveAs(path)
    freecad.closeDocument(doc.Name)
    reopened = freecad.openDocument(path)
    try:
        for obj in reopened.Objects:
            obj.touch()
        reopened.recompute()
        assert not [o.Label for o in reopened.Objects if "Invalid" in o.State or "Error" in o.State]
        assert _snapshot(reopened) == before
    finally:
        freecad.closeDocument(reopened.Name)


def test_failed_extraction_leaves_the_document_as_it_was(document, freecad):
    from WireWorkbench.features import operations
    doc, mesh = document
    planes = [operations.add_slice_plane(mesh, parse_plane(t)) for t in ("z=40", "z=400")]
    names = [o.Name for o in doc.Objects]
    with pytest.raises(WireWBError, match="misses the shape"):
        operations.in_transaction(doc, "Extract contours", lambda d: operations.extract_contours(planes))
    assert [o.Name for o in doc.Objects] == names


def test_user_errors(document):
    from WireWorkbench.features import operations
    doc, mesh = document
    with pytest.raises(WireWBError, match="select a mesh or a solid"):
        operations.add_slice_plane(None)
    with pytest.raises(WireWBError, match="select slice planes"):
        operations.extract_contours([])
    twins = [operations.add_slice_plane(mesh, parse_plane("z=30")) for _ in range(2)]
    with pytest.raises(WireWBError, match="coincide"):
        operations.extract_contours(twins)


def test_undo_removes_the_contours(document):
    from WireWorkbench.features import operations
    doc, mesh = document
    planes = operations.in_transaction(
        doc, "Add planes", lambda d: [operations.add_slice_plane(mesh, parse_plane(t)) for t in PLANES])
    count = len(doc.Objects)
    operations.in_transaction(doc, "Extract contours", lambda d: operations.extract_contours(planes))
    assert len(doc.Objects) > count
    doc.undo()
    assert len(doc.Objects) == count


def test_left_out_and_deleted_contours_drop_their_crossings(document):
    from WireWorkbench.features.operations import remove_crossings_of
    from WireWorkbench.features.structure import structure_data
    doc, mesh = document
    planes, (contours, structure, _) = _slice(doc, mesh)
    contours[2].Included = False          # the user leaves the oblique contour out
    doc.recompute()
    assert structure.CrossingCount == 2 and len(structure_data(structure).contours) == 2
    assert not [o.Label for o in doc.Objects if "Invalid" in o.State]
    contours[2].Included = True
    doc.recompute()
    assert structure.CrossingCount == 6
    remove_crossings_of(contours[1])      # what deleting a contour in the tree does first
    doc.removeObject(contours[1].Name)
    doc.recompute()
    assert len(structure.Group) == 2 and structure.CrossingCount == 2
    assert not [o.Label for o in doc.Objects if "Invalid" in o.State]


def test_solids_get_the_same_crossings_in_the_document_as_on_the_command_line(freecad):
    import Part
    from WireWorkbench.cad.slicing import slice_shape
    from WireWorkbench.features import operations
    planes = ["origin=0,0,5 normal=0,0.3,1", "origin=3,0,0 normal=1,0.2,0", "origin=0,2,0 normal=0.1,1,0"]
    doc = freecad.newDocument("WireWBSolid")
    try:
        ball = doc.addObject("Part::Feature", "Ball")
        ball.Shape = Part.makeSphere(20).fuse(Part.makeCylinder(8, 40))
        plane_objs = [operations.add_slice_plane(ball, parse_plane(t)) for t in planes]
        _, structure, _ = operations.extract_contours(plane_objs)
        command_line = slice_shape("brep", ball.Shape, [parse_plane(t) for t in planes])
        assert structure.CrossingCount == len(structure.Group) == len(command_line.structure.crossings) == 6
    finally:
        freecad.closeDocument(doc.Name)
