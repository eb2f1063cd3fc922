"""`wirewb fit` as scripts use it (the issue's JSON contract), FCStd input and
the Part wire built from fitted segments (FreeCAD), the demo stage."""
import json
import math
import os
import subprocess

import numpy as np
import pytest

from WireWorkbench.fabrication.bend_program import from_json, replay

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEART = os.path.join(ROOT, "examples", "curves", "heart.svg")


def wirewb(*args):
    proc = subprocess.run([os.path.join(ROOT, "wirewb")] + [str(a) for a in args],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=120)
    return proc.returncode, proc.stdout.decode(), proc.stderr.decode()


def check_contract(data):
    assert set(data) >= {"segments", "program", "max_error", "mean_error", "counts"}
    assert set(data["counts"]) == {"segments", "lines", "arcs"}
    assert data["counts"]["segments"] == len(data["segments"])
    for seg in data["segments"]:
        assert set(seg) >= {"type", "start", "end", "length", "radius", "center"}
        assert seg["type"] in ("line", "arc")
        assert len(seg["start"]) == len(seg["end"]) == 3
        assert (seg["radius"] is None) == (seg["type"] == "line")
    for before, after in zip(data["segments"], data["segments"][1:]):
        assert np.allclose(before["end"], after["start"], atol=1e-9)
    # the program replayed in the placement frame lands on every segment end
    program = from_json(data["program"])
    traced = replay(program)
    ends = [traced.points[v] for v, s in zip(traced.vertices, program.steps) if s.op in ("feed", "arc")]
    placement = data["placement"]
    world = np.asarray(placement["origin"]) + np.array(ends) @ np.asarray(placement["rotation"]).T
    assert np.abs(world - np.array([s["end"] for s in data["segments"]])).max() < 1e-6


@pytest.mark.parametrize("method", ["dp", "baseline"])
def test_fit_writes_the_contract_for_the_heart(tmp_path, method):
    out, program = tmp_path / "fitted.json", tmp_path / "program.json"
    code, stdout, stderr = wirewb("fit", HEART, "--method", method, "--out", out, "--program", program)
    assert code == 0, stderr
    data = json.loads(out.read_text())
    check_contract(data)
    assert data["method"] == method and data["eps"] == 0.6 and data["machine"] == "tuneit-desktop"
    assert json.loads(program.read_text()) == data["program"]
    if method == "dp":
        assert data["fabricable"] and data["max_error"] <= 0.6
        assert data["counts"]["arcs"] > 0 and data["counts"]["lines"] > 0
        assert "%d segments" % data["counts"]["segments"] in stdout


def test_fit_reads_csv_with_options(tmp_path):
    wire = tmp_path / "zigzag.csv"
    wire.write_text("x,y,z\n0,0,0\n20,0,0\n20,20,0\n40,20,10\n")
    out = tmp_path / "fitted.json"
    code, _, stderr = wirewb("fit", wire, "--machine", "tuneit-desktop", "--eps", "0.3",
                             "--scale", "2", "--out", out)
    assert code == 0, stderr
    data = json.loads(out.read_text())
    check_contract(data)
    assert [s["length"] for s in data["segments"]] == pytest.approx([40, 40, 2 * math.sqrt(500)])
    assert any(step["op"] == "rotate" for step in data["program"]["steps"])


def test_demo_stage_writes_fit_and_program(tmp_path):
    from WireWorkbench.cli.demo_stages import STAGES
    stage = dict(STAGES)["fit"]
    results = {}
    stage(str(tmp_path), results)
    assert os.path.isfile(results["fit"]["fitted"]) and os.path.isfile(results["fit"]["program"])
    assert results["fit"]["fitted"] == str(tmp_path / "fit" / "fitted.json")
    check_contract(json.loads((tmp_path / "fit" / "fitted.json").read_text()))


def make_document(freecad, path, build):
    import Part   # noqa: F401  (FreeCAD's module, importable once FreeCAD is)
    doc = freecad.newDocument("WireWBFitTest")
    try:
        build(doc)
        doc.recompute()
        doc.saveAs(str(path))
    finally:
        freecad.closeDocument(doc.Name)


def test_fcstd_wire_is_fitted_and_rebuilt_as_a_part_wire(tmp_path, freecad):
    import Part
    from WireWorkbench.cad.wires import document_polyline
    V = freecad.Vector
    path = tmp_path / "wire.FCStd"

    def build(doc):   # a line, a tangent half circle of radius 30, a line: an open stadium half
        edges = [Part.LineSegment(V(0, 0, 0), V(100, 0, 0)).toShape(),
                 Part.Arc(V(100, 0, 0), V(130, 30, 0), V(100, 60, 0)).toShape(),
                 Part.LineSegment(V(100, 60, 0), V(0, 60, 0)).toShape()]
        doc.addObject("Part::Feature", "Wire").Shape = Part.Wire(edges)
    make_document(freecad, path, build)
    before = path.read_bytes()
    points, closed, label = document_polyline(str(path))
    assert label == "Wire" and not closed
    assert np.allclose(points[0], [0, 0, 0]) and np.allclose(points[-1], [0, 60, 0])
    out = tmp_path / "fitted.json"
    code, _, stderr = wirewb("fit", path, "--out", out)
    assert code == 0, stderr
    assert path.read_bytes() == before                      # the document is left as it was
    data = json.loads(out.read_text())
    check_contract(data)
    assert [s["type"] for s in data["segments"]] == ["line", "arc", "line"]
    assert data["segments"][1]["radius"] == pytest.approx(30.0, abs=0.05)

    from WireWorkbench.cad.wires import fitted_wire, shape_polyline
    from WireWorkbench.tuneit.fitting import fit_wire
    source = Part.Wire([Part.LineSegment(V(0, 0, 0), V(100, 0, 0)).toShape(),
                        Part.Arc(V(100, 0, 0), V(130, 30, 0), V(100, 60, 0)).toShape(),
                        Part.LineSegment(V(100, 60, 0), V(0, 60, 0)).toShape()])
    result = fit_wire(*shape_polyline(source))
    wire = fitted_wire(result.segments)
    assert isinstance(wire, Part.Wire) and len(wire.Edges) == 3
    assert wire.Length == pytest.approx(sum(s.length for s in result.segments), rel=1e-9)
    assert [type(e.Curve).__name__ for e in wire.Edges] == ["Line", "Circle", "Line"]
    for edge, seg in zip(wire.Edges, result.segments):
        assert np.allclose([edge.Vertexes[-1].Point[k] for k in range(3)], seg.end, atol=1e-7)


def test_fcstd_with_two_wires_or_none_is_refused(tmp_path, freecad):
    import Part
    V = freecad.Vector
    two = tmp_path / "two.FCStd"

    def build(doc):
        for k in range(2):
            doc.addObject("Part::Feature", "W%d" % k).Shape = Part.Wire(
                [Part.LineSegment(V(0, 10 * k, 0), V(50, 10 * k, 0)).toShape()])
    make_document(freecad, two, build)
    code, _, stderr = wirewb("fit", two, "--out", tmp_path / "f.json")
    assert code == 2 and "has 2 wires (W0, W1)" in stderr
    solid = tmp_path / "box.FCStd"
    make_document(freecad, solid, lambda doc: doc.addObject("Part::Box", "Box"))
    code, _, stderr = wirewb("fit", solid, "--out", tmp_path / "f.json")
    assert code == 2 and "has no wire, sketch or edges to fit" in stderr
    assert not (tmp_path / "f.json").exists()


def test_fcstd_sketch_line_arc_line_is_fitted_exactly(tmp_path, freecad):
    import Part
    import Sketcher
    V = freecad.Vector
    path = tmp_path / "sketch.FCStd"

    def build(doc):   # 80 mm line, half circle of radius 40 tangent to it, 80 mm line back
        sketch = doc.addObject("Sketcher::SketchObject", "Sketch")
        sketch.addGeometry(Part.LineSegment(V(0, 0, 0), V(80, 0, 0)))
        sketch.addGeometry(Part.ArcOfCircle(Part.Circle(V(80, 40, 0), V(0, 0, 1), 40),
                                            -math.pi / 2, math.pi / 2))
        sketch.addGeometry(Part.LineSegment(V(80, 80, 0), V(0, 80, 0)))
        sketch.addConstraint(Sketcher.Constraint("Coincident", 0, 2, 1, 1))
        sketch.addConstraint(Sketcher.Constraint("Coincident", 1, 2, 2, 1))
    make_document(freecad, path, build)
    out = tmp_path / "fitted.json"
    code, _, stderr = wirewb("fit", path, "--out", out)
    assert code == 0, stderr
    data = json.loads(out.read_text())
    assert [(s["type"], round(s["length"], 6), s["radius"] and round(s["radius"], 6))
            for s in data["segments"]] == [("line", 80.0, None), ("arc", round(40 * math.pi, 6), 40.0),
                                           ("line", 80.0, None)]
    # every point on the chain; between them the arc is the discretization's sagitta off its chords
    from WireWorkbench.cad.wires import DEFLECTION_MM
    assert data["mean_error"] < 1e-6 and data["max_error"] <= 1.25 * DEFLECTION_MM
    assert [s["op"] for s in data["program"]["steps"]] == ["feed", "arc", "feed", "cut"]


def test_fcstd_scaled_before_it_is_discretized(tmp_path, freecad):
    """A 4 mm icon-sized shape (a line, half an ellipse of semi-axes 1.6 and 1.2 mm, a line)
    fitted at --scale 25: the points are taken on the scaled curve, so the reported maximum
    error is the true one. Second computation: OCC's own distances between the fitted Part wire
    and the exact scaled wire, sampled every 0.05 mm. (Scaled after discretizing, this shape
    came out 0.47 mm off the true curve while the fit reported at most 0.3.)"""
    import Part
    from WireWorkbench.cad.wires import fitted_wire
    from WireWorkbench.cli.fit_cmd import fit_file
    V = freecad.Vector

    def icon(size):
        centre = V(4 * size, 1.2 * size, 0)
        ellipse = Part.Ellipse(centre + V(1.6 * size, 0, 0), centre + V(0, 1.2 * size, 0), centre)
        return Part.Wire([Part.LineSegment(V(0, 0, 0), V(4 * size, 0, 0)).toShape(),
                          Part.ArcOfEllipse(ellipse, -math.pi / 2, math.pi / 2).toShape(),
                          Part.LineSegment(V(4 * size, 2.4 * size, 0), V(0, 2.4 * size, 0)).toShape()])
    path = tmp_path / "icon.FCStd"
    make_document(freecad, path, lambda doc: setattr(doc.addObject("Part::Feature", "Icon"), "Shape", icon(1)))
    eps = 0.3
    result = fit_file(str(path), eps=eps, scale=25.0)
    truth, fitted = icon(25), fitted_wire(result.segments)

    def farthest(from_wire, to_wire):
        samples = from_wire.discretize(Distance=0.05)
        return max(to_wire.distToShape(Part.Vertex(p))[0] for p in samples)
    true_error = max(farthest(truth, fitted), farthest(fitted, truth))
    assert 0.05 < true_error <= eps + 1e-6
    assert result.max_error == pytest.approx(true_error, abs=0.03)   # the points are 0.02 mm from the curve
