"""./wirewb slice as scripts use it: the JSON contract and one-line errors with exit 2."""
import json
import os
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXAMPLE = os.path.join(ROOT, "examples", "blob.obj")


def wirewb(*args):
    proc = subprocess.run([os.path.join(ROOT, "wirewb")] + list(args),
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=120)
    return proc.returncode, proc.stdout.decode(), proc.stderr.decode()


def test_slice_writes_the_contract(tmp_path, freecad):
    out = tmp_path / "contours.json"
    code, stdout, stderr = wirewb("slice", EXAMPLE, "--plane", "z=40", "--plane", "x=0",
                                  "--plane", "origin=0,0,40 normal=0,1,0.2", "--spacing", "4", "--out", str(out))
    assert code == 0, stderr
    data = json.loads(out.read_text())
    assert data["units"] == "mm"
    assert [c["id"] for c in data["contours"]] == [1, 2, 3]
    for contour in data["contours"]:
        assert set(contour) >= {"id", "plane", "closed", "points"} and contour["closed"]
        assert set(contour["plane"]) == {"origin", "normal"}
    assert len(data["crossings"]) == 6
    for crossing in data["crossings"]:
        a, b = crossing["contours"]
        for side, contour_id in enumerate((a, b)):
            points = data["contours"][contour_id - 1]["points"]
            assert points[crossing["vertices"][side]] == crossing["point"] or \
                max(abs(p - q) for p, q in zip(points[crossing["vertices"][side]], crossing["point"])) < 1e-9
    assert "6 crossings" in stdout


def test_step_solid_is_sliced_with_occ(tmp_path, freecad):
    import Part
    step = str(tmp_path / "box.step")
    Part.makeBox(40, 30, 20).exportStep(step)
    out = tmp_path / "box.json"
    code, _, stderr = wirewb("slice", step, "--plane", "z=10", "--plane", "x=20", "--out", str(out))
    assert code == 0, stderr
    data = json.loads(out.read_text())
    assert len(data["contours"]) == 2 and len(data["crossings"]) == 2
    rectangle = {tuple(p) for p in data["contours"][0]["points"]}
    assert {(0, 0, 10), (40, 0, 10), (40, 30, 10), (0, 30, 10)} <= rectangle


@pytest.mark.parametrize("args, message", [
    (["--plane", "z=400"], "plane 1: the plane through (0, 0, 400) with normal (0, 0, 1) misses the shape"),
    (["--plane", "z=10", "--plane", "z=10"], "planes 1 and 2 coincide"),
    (["--plane", "q=1"], "cannot read plane 'q=1'"),
    ([], "give at least one --plane"),
    (["--plane", "z=40", "--spacing", "-1"], "point spacing must be a number of at least"),
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, freecad, args, message):
    out = tmp_path / "never.json"
    code, _, stderr = wirewb("slice", EXAMPLE, *args, "--out", str(out))
    assert code == 2
    assert message in stderr and len(stderr.strip().splitlines()) == 1 and "Traceback" not in stderr
    assert not out.exists()


@pytest.mark.parametrize("content, suffix, message", [
    ("not a mesh at all\n", ".obj", "is not a mesh"),
    ("solid x\nendsolid\n", ".stl", "is not a"),
    ("hello", ".txt", "unsupported file type"),
])
def test_files_that_are_not_meshes(tmp_path, freecad, content, suffix, message):
    bad = tmp_path / ("bad" + suffix)
    bad.write_text(content)
    code, _, stderr = wirewb("slice", str(bad), "--plane", "z=0", "--out", str(tmp_path / "x.json"))
    assert code == 2 and message in stderr and "Traceback" not in stderr


def test_missing_file_and_missing_output_folder(tmp_path, freecad):
    code, _, stderr = wirewb("slice", str(tmp_path / "nope.obj"), "--plane", "z=0", "--out", "x.json")
    assert code == 2 and "no such file" in stderr
    code, _, stderr = wirewb("slice", EXAMPLE, "--plane", "z=40", "--out", str(tmp_path / "no" / "x.json"))
    assert code == 2 and "does not exist" in stderr


def test_fcstd_with_a_solid_is_sliced_and_left_unchanged(tmp_path, freecad):
    import Part
    doc = freecad.newDocument("WireWBSolid")
    cylinder = doc.addObject("Part::Feature", "Cylinder")
    cylinder.Shape = Part.makeCylinder(20, 50)
    path = tmp_path / "solid.FCStd"
    doc.saveAs(str(path))
    freecad.closeDocument(doc.Name)
    before = path.read_bytes()
    out = tmp_path / "c.json"
    code, _, stderr = wirewb("slice", str(path), "--plane", "z=25", "--plane", "x=0",
                             "--deflection", "0.01", "--out", str(out))
    assert code == 0, stderr
    data = json.loads(out.read_text())
    circle = [c for c in data["contours"] if c["plane"]["normal"] == [0.0, 0.0, 1.0]][0]
    radii = [(x * x + y * y) ** 0.5 for x, y, _ in circle["points"]]
    assert max(radii) <= 20 + 1e-9 and min(radii) >= 20 - 0.01 - 1e-9   # within the chordal tolerance
    assert len(data["crossings"]) == 2
    assert path.read_bytes() == before


@pytest.mark.parametrize("args, message", [
    (["--spacing", "nan"], "point spacing must be a number of at least"),
    (["--spacing", "1e-9"], "point spacing must be a number of at least"),
    (["--deflection", "-1"], "chordal tolerance (deflection) must be a positive number"),
    (["--deflection", "0"], "chordal tolerance (deflection) must be a positive number"),
])
def test_numbers_out_of_range_are_refused(tmp_path, freecad, args, message):
    import Part
    step = str(tmp_path / "ball.step")
    Part.makeSphere(20).exportStep(step)
    code, _, stderr = wirewb("slice", step, "--plane", "z=5", "--plane", "x=3", *args,
                             "--out", str(tmp_path / "x.json"))
    assert code == 2 and message in stderr and "Traceback" not in stderr


def test_scale_slices_the_scaled_shape_and_ids_name_each_crossing(tmp_path, freecad):
    """--scale 2: the planes are placed on the doubled shape; the same contours, twice the size."""
    outs = [tmp_path / "once.json", tmp_path / "twice.json"]
    for out, scale, z in zip(outs, ("1", "2"), ("40", "80")):
        code, _, stderr = wirewb("slice", EXAMPLE, "--scale", scale, "--plane", "z=" + z, "--plane", "x=0",
                                 "--out", str(out))
        assert code == 0, stderr
    once, twice = (json.loads(out.read_text()) for out in outs)
    for a, b in zip(once["contours"], twice["contours"]):
        assert abs(max(map(max, b["points"])) - 2 * max(map(max, a["points"]))) < 1e-6
    assert [c["id"] for c in twice["crossings"]] == [c["id"] for c in once["crossings"]] == ["1-2.1", "1-2.2"]
    code, _, stderr = wirewb("slice", EXAMPLE, "--scale", "0", "--plane", "z=40", "--out", str(outs[0]))
    assert code == 2 and "--scale must be a positive number" in stderr
