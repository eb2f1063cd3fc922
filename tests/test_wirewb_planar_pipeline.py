"""One planar pipeline: the command line (no document) and the document give the same
contours, crossing ids and report; a moved plane sections the shape once per plane."""
import numpy as np
import pytest

from conftest import shared_path
from WireWorkbench.planar.generate import general_planes
from WireWorkbench.planar.report import layer_and_report, report_lines
from WireWorkbench.profiles import load_material

STEEL = load_material("steel-3mm")
SAME_REPORT_KEYS = ("stable", "assembly_order", "partial_order", "blocking_wires",
                    "modified_contours", "material", "window_mm")


def step_solid(path):
    """A STEP file of a ball with a rod through it (B-rep: discretized sections)."""
    import Part
    Part.makeSphere(40).fuse(Part.makeCylinder(14, 110, __import__("FreeCAD").Vector(0, 0, -55))).exportStep(path)
    return path


def document_path(freecad, path, planes, spacing):
    """(Structure data, LayeringResult, report) made in a document, as the GUI does."""
    from WireWorkbench.features import operations
    from WireWorkbench.features.design import add_source
    from WireWorkbench.features.structure import structure_data
    doc = freecad.newDocument("WireWBPipeline")
    try:
        source = add_source(doc, path)
        plane_objs = [operations.add_slice_plane(source, plane) for plane in planes]
        _, group, _ = operations.extract_contours(plane_objs, spacing)
        data = structure_data(group)
        result, report, _, _ = operations.layer_structure_group(group, STEEL.name)
        labels = sorted(o.Label for o in group.Group)
        return data, result, report, labels
    finally:
        freecad.closeDocument(doc.Name)


def comparable(report):
    crossings = [(c["id"], c["configuration"], c["top"]) for c in report["crossings"]]
    steps = [(s["contours"], s["stable"]) for s in report["verification"]["steps"]]
    metric = {k: round(v, 9) for k, v in report["metric"].items()}    # points pass through App.Vector
    return {k: report.get(k) for k in SAME_REPORT_KEYS}, metric, crossings, steps


@pytest.mark.parametrize("name", ["teddy.obj", "duck.obj", "ball-and-rod.step"])
def test_command_line_and_document_give_the_same_structure_and_report(freecad, tmp_path, name):
    from WireWorkbench.cad.shapes import load_shape_file
    from WireWorkbench.cad.slicing import slice_shape_file
    path = step_solid(str(tmp_path / name)) if name.endswith(".step") else shared_path("meshes", name)
    kind, data = load_shape_file(path)
    points = data[0] if kind == "mesh" else np.array([(v.X, v.Y, v.Z) for v in data.Vertexes])
    low, high = (points.min(axis=0), points.max(axis=0)) if kind == "mesh" else \
        (np.array([data.BoundBox.XMin, data.BoundBox.YMin, data.BoundBox.ZMin]),
         np.array([data.BoundBox.XMax, data.BoundBox.YMax, data.BoundBox.ZMax]))
    planes = general_planes(low, high, 4)
    spacing = float(np.linalg.norm(high - low)) / 100
    command_line = slice_shape_file(path, planes, spacing).structure
    cli_result, cli_report = layer_and_report(command_line, STEEL)
    doc_structure, doc_result, doc_report, labels = document_path(freecad, path, planes, spacing)
    assert [c.id for c in doc_structure.contours] == [c.id for c in command_line.contours]
    for a, b in zip(doc_structure.contours, command_line.contours):
        assert a.closed == b.closed and np.allclose(a.points, b.points, atol=1e-9)
    ids = [c.id for c in command_line.crossings]
    assert [c.id for c in doc_structure.crossings] == ids and len(set(ids)) == len(ids)
    assert labels == sorted("Crossing %s" % i for i in ids)      # document labels are the report's ids
    assert [c.vertices for c in doc_structure.crossings] == [c.vertices for c in command_line.crossings]
    assert comparable(doc_report) == comparable(cli_report)
    for report in (cli_report, doc_report):                     # the step-by-step re-check, both ways
        assert report["verification"]["steps"]
        assert any(line.startswith("re-check") for line in report_lines(report))


def test_moving_a_plane_in_a_saved_document_sections_once_per_plane(document, freecad, tmp_path,
                                                                      monkeypatch):
    from WireWorkbench.cad import shapes
    from WireWorkbench.features import operations
    from WireWorkbench.geometry import slicing
    from WireWorkbench.geometry.planes import parse_plane
    doc, mesh = document
    planes = [operations.add_slice_plane(mesh, parse_plane(t))
              for t in ("z=40", "x=0", "y=0", "origin=25,0,40 normal=1,0,0.4")]
    contours, structure, _ = operations.extract_contours(planes, 4.0)
    assert len(contours) == 4
    path = str(tmp_path / "design.FCStd")
    moved = planes[1].Name
    doc.saveAs(path)
    freecad.closeDocument(doc.Name)
    reopened = freecad.openDocument(path)
    try:
        calls = {"section": 0, "arrays": 0}
        section, arrays = slicing.MeshSource.section, shapes.mesh_arrays

        def counted_section(self, plane):
            calls["section"] += 1
            return section(self, plane)

        def counted_arrays(mesh_object):
            calls["arrays"] += 1
            return arrays(mesh_object)

        monkeypatch.setattr(slicing.MeshSource, "section", counted_section)
        monkeypatch.setattr("WireWorkbench.cad.convert.mesh_arrays", counted_arrays)
        plane = reopened.getObject(moved)
        before = [tuple(o.Point) for o in reopened.Objects if o.Name.startswith("Crossing")]
        plane.Placement = freecad.Placement(freecad.Vector(6, 0, 40), plane.Placement.Rotation)
        reopened.recompute()
        assert calls == {"section": 4, "arrays": 1}     # one section per plane, the mesh converted once
        after = [tuple(o.Point) for o in reopened.Objects if o.Name.startswith("Crossing")]
        assert after != before
        assert not [o.Label for o in reopened.Objects if "Invalid" in o.State or "Error" in o.State]
    finally:
        freecad.closeDocument(reopened.Name)
