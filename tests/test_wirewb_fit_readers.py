"""Wire readers with known answers: SVG transforms and shapes, CSV, JSON, OBJ
polylines and closed B-spline control points, Quick, Draw!, Hershey."""
import json
import math

import numpy as np
import pytest

from WireWorkbench.geometry import wire_io


def test_svg_applies_transforms_and_reads_every_shape(tmp_path):
    drawing = tmp_path / "shapes.svg"
    drawing.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" width="200mm" height="100mm" viewBox="0 0 200 100">'
        '<g transform="translate(10 20) scale(2)"><path d="M 0 0 L 30 0 L 30 10"/></g>'
        '<rect x="100" y="10" width="40" height="20"/>'
        '<circle cx="50" cy="70" r="20"/>'
        '</svg>')
    path, rect, circle = wire_io.read_svg(str(drawing))
    # the path, scaled by 2 then moved by (10, 20); y flipped so it reads as drawn
    assert np.allclose(path.points, [[10, -20, 0], [70, -20, 0], [70, -40, 0]], atol=1e-4)
    assert not path.closed
    assert rect.closed and len(rect.points) == 4
    assert rect.length() == pytest.approx(120.0, abs=1e-3)
    assert circle.closed
    assert circle.length() == pytest.approx(2 * math.pi * 20, rel=2e-3)
    radii = np.linalg.norm(circle.points[:, :2] - [50, -70], axis=1)
    assert np.allclose(radii, 20.0, atol=1e-3)


def test_svg_in_inches_is_read_in_mm(tmp_path):
    drawing = tmp_path / "inch.svg"
    drawing.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="2in" height="1in" '
                       'viewBox="0 0 2 1"><path d="M 0 0.5 L 2 0.5"/></svg>')
    (line,) = wire_io.read_svg(str(drawing))
    assert line.length() == pytest.approx(50.8, abs=1e-3)


def test_csv_and_json_polylines(tmp_path):
    csv_file = tmp_path / "w.csv"
    csv_file.write_text("# a triangle\nx,y\n0,0\n30,0\n0,40\n0,0\n")
    (wire,) = wire_io.read_wires(str(csv_file))
    assert wire.closed and len(wire.points) == 3 and wire.length() == pytest.approx(120.0)
    json_file = tmp_path / "w.json"
    json_file.write_text(json.dumps({"points": [[0, 0, 0], [10, 0, 5], [10, 10, 5]], "closed": False}))
    (wire,) = wire_io.read_wires(str(json_file))
    assert not wire.closed and wire.points.shape == (3, 3)
    json_file.write_text(json.dumps([[0, 0], [10, 0]]))
    assert wire_io.read_wires(str(json_file))[0].points.tolist() == [[0, 0, 0], [10, 0, 0]]


def test_slice_contours_json(tmp_path):
    contours = tmp_path / "contours.json"
    contours.write_text(json.dumps({"units": "mm", "contours": [
        {"id": 1, "closed": True, "points": [[0, 0, 5], [40, 0, 5], [40, 30, 5], [0, 30, 5]]},
        {"id": 2, "closed": False, "points": [[0, 0, 0], [0, 0, 50]]}], "crossings": []}))
    first, second = wire_io.read_wires(str(contours))
    assert first.closed and first.length() == pytest.approx(140.0) and first.name.endswith("contour 1")
    assert not second.closed and second.length() == pytest.approx(50.0)


def test_obj_polylines_in_pieces_and_loops(tmp_path):
    pieces = tmp_path / "pieces.obj"
    pieces.write_text("v 0 0 0\nv 10 0 0\nv 10 10 0\nv 0 10 0\nl 1 2\nl 2 3\nl 3 4\nl 4 1\n")
    (loop,) = wire_io.read_obj(str(pieces))
    assert loop.closed and len(loop.points) == 4 and loop.length() == pytest.approx(40.0)
    open_chain = tmp_path / "open.obj"
    open_chain.write_text("v 0 0 0\nv 10 0 0\nv 10 10 0\nl 3 2 1\n")
    (chain,) = wire_io.read_obj(str(open_chain))
    assert not chain.closed and chain.length() == pytest.approx(20.0)


def test_closed_bspline_controls_are_sampled(tmp_path):
    """A uniform cubic B-spline on the square's corners is a smooth closed
    curve inside the square, symmetric about its centre."""
    controls = tmp_path / "square_controls.obj"
    controls.write_text("v 0 0 0\nv 60 0 0\nv 60 60 0\nv 0 60 0\n")
    (curve,) = wire_io.read_obj(str(controls))
    assert curve.closed and len(curve.points) == 4 * wire_io.BSPLINE_SAMPLES_PER_SPAN
    assert np.allclose(curve.points.mean(axis=0), [30, 30, 0])
    assert curve.points[:, :2].min() > 0 and curve.points[:, :2].max() < 60
    # at a knot the point is (P0 + 4 P1 + P2) / 6
    assert np.allclose(curve.points[0], [50, 10, 0])


def test_quickdraw_and_hershey(tmp_path):
    sketch = tmp_path / "s.ndjson"
    sketch.write_text(json.dumps({"word": "z", "drawing": [[[0, 10, 10, 20], [0, 0, 0, 5]]]}) + "\n")
    (stroke,) = wire_io.read_quickdraw(str(sketch))
    assert stroke.points[:, :2].tolist() == [[0, 0], [10, 0], [20, -5]]   # repeat dropped, y up
    font = tmp_path / "f.jhf"
    # glyph with margins "JZ", a stroke, a pen-up " R", then a second stroke
    font.write_text("12345  6JZNFNM RVFVM\n")
    strokes = wire_io.read_hershey(str(font), 0)
    assert [s.points[:, :2].tolist() for s in strokes] == [[[-4, 12], [-4, 5]], [[4, 12], [4, 5]]]
