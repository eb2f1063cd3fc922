"""Bad input, table-driven (issue 13, items 4 to 10): every case is a generated file or argument
that once hung, crashed, ran out of memory or replaced a file.  Each runs the CLI in a child
process limited to 1.5 GB of address space and 20 s, and must end with exit 2, one line on
stderr, no traceback, and every file of its folder (inputs and outputs) unchanged."""
import hashlib
import json
import os
import re
import resource
import stat
import struct
import subprocess
import time

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXAMPLE_MESH = os.path.join(ROOT, "examples", "blob.obj")
MEMORY_BOUND = 1536 << 20       # bytes of address space (FreeCAD and OCC load in about 700 MB)
TIME_BOUND = 30.0               # seconds: a hang is caught, a machine shared by many jobs is not
UNWRITABLE = "/sys"             # refuses new files even to root (chmod does not stop root)

TRIANGLE = "v 0 0 0\nv 10 0 0\nv 0 10 0\n"
PROGRAM = {"format": "wirewb-bend-program", "version": 1, "units": {"length": "mm", "angle": "deg"},
           "wire": {"material": "steel-3mm", "diameter": 3.0}, "machine": "grbl-bender",
           "steps": [{"op": "feed", "length": 20.0}, {"op": "bend", "angle": 90.0},
                     {"op": "feed", "length": 10.0}, {"op": "cut"}]}
SQUARE = [[0, 0], [50, 0], [50, 50], [0, 50]]
PLY_HEADER = ("ply\nformat %s 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
              "property float z\nelement face %d\nproperty list uchar int vertex_indices\nend_header\n")


def _program(**change):
    return json.dumps(dict(PROGRAM, **change))


def _cube_obj(shared):
    """A 20 mm cube as an OBJ; shared=False gives every triangle its own three vertices."""
    corners = [(x, y, z) for x in (0, 20) for y in (0, 20) for z in (0, 20)]
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
             (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    if shared:
        return "".join("v %g %g %g\n" % c for c in corners) + \
            "".join("f %d %d %d\n" % tuple(i + 1 for i in f) for f in faces)
    lines = []
    for k, face in enumerate(faces):
        lines += ["v %g %g %g" % corners[i] for i in face] + ["f %d %d %d" % (3 * k + 1, 3 * k + 2, 3 * k + 3)]
    return "\n".join(lines) + "\n"


def _use_bomb(levels=12):
    """Each level a group of ten <use> of the previous one: 10**levels copies from about 1.5 KB."""
    defs = ['<path id="l0" d="M0,0 L1,1"/>']
    for k in range(1, levels + 1):
        defs.append('<g id="l%d">%s</g>' % (k, '<use href="#l%d"/>' % (k - 1) * 10))
    return ('<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm"><defs>%s</defs>'
            '<use href="#l%d"/></svg>' % ("".join(defs), levels))


def _deep_svg(depth=5000):
    return ('<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm">' + "<g>" * depth +
            '<path d="M0,0 L10,10 L20,0"/>' + "</g>" * depth + "</svg>")


def _svg(path_data):
    return ('<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm">'
            '<path d="%s"/></svg>' % path_data)


# (id, {file name: content}, argument list; names of the files stand for their paths)
CASES = [
    # 4: mesh files checked before FreeCAD reads them
    ("4-off-words", {"m.off": "OFF\nfoo bar baz\n"}, ["slice", "m.off", "--plane", "z=0", "--out", "o.json"]),
    ("4-off-empty", {"m.off": "OFF\n"}, ["slice", "m.off", "--plane", "z=0", "--out", "o.json"]),
    ("4-off-binary-junk", {"m.off": b"OFF\n" + bytes(range(256)) * 8},
     ["slice", "m.off", "--plane", "z=0", "--out", "o.json"]),
    ("4-off-count", {"m.off": "OFF\n1000000000 1 0\n0 0 0\n3 0 0 0\n"},
     ["slice", "m.off", "--plane", "z=0", "--out", "o.json"]),
    ("4-off-index", {"m.off": "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"},
     ["slice", "m.off", "--plane", "z=0", "--out", "o.json"]),
    ("4-ply-count", {"m.ply": (PLY_HEADER % ("binary_little_endian", 10 ** 9, 1)).encode() + bytes(40)},
     ["slice", "m.ply", "--plane", "z=0", "--out", "o.json"]),
    ("4-ply-index", {"m.ply": PLY_HEADER % ("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n"},
     ["slice", "m.ply", "--plane", "z=0", "--out", "o.json"]),
    ("4-ply-header", {"m.ply": "ply\nformat ascii 1.0\nelement vertex abc\nend_header\n"},
     ["slice", "m.ply", "--plane", "z=0", "--out", "o.json"]),
    ("4-stl-count", {"m.stl": bytes(80) + struct.pack("<I", 10 ** 6) + bytes(50)},
     ["slice", "m.stl", "--plane", "z=0", "--out", "o.json"]),
    ("4-stl-text", {"m.stl": "solid x\nfacet normal nonsense\n"},
     ["slice", "m.stl", "--plane", "z=0", "--out", "o.json"]),
    ("4-bms-junk", {"m.bms": bytes(range(256)) * 12}, ["slice", "m.bms", "--plane", "z=0", "--out", "o.json"]),
    ("4-obj-face-index-0", {"m.obj": TRIANGLE + "f 0 1 2\n"}, ["slice", "m.obj", "--plane", "z=0", "--out", "o.json"]),
    ("4-obj-face-out-of-range", {"m.obj": TRIANGLE + "f 1 2 9\n"},
     ["slice", "m.obj", "--plane", "z=0", "--out", "o.json"]),
    ("4-obj-far-vertex", {"m.obj": TRIANGLE + "v 0 0 1e300\nf 1 2 4\n"},
     ["slice", "m.obj", "--plane", "z=1", "--out", "o.json"]),
    # 5: planes
    ("5-normal-overflow", {}, ["slice", EXAMPLE_MESH, "--plane", "origin=0,0,40 normal=0,0,1e300", "--out", "o.json"]),
    ("5-offset-infinite", {}, ["slice", EXAMPLE_MESH, "--plane", "z=1e999", "--out", "o.json"]),
    ("5-offset-nan", {}, ["slice", EXAMPLE_MESH, "--plane", "z=nan", "--out", "o.json"]),
    ("5-origin-far", {}, ["slice", EXAMPLE_MESH, "--plane", "origin=0,0,1e300 normal=0,0,1", "--out", "o.json"]),
    # 6: output paths
    ("6-slice-unwritable", {}, ["slice", EXAMPLE_MESH, "--plane", "z=40", "--out", UNWRITABLE + "/o.json"]),
    ("6-fit-unwritable", {"w.csv": "0,0\n50,0\n50,50\n"}, ["fit", "w.csv", "--out", UNWRITABLE + "/o.json"]),
    ("6-export-unwritable", {"p.json": _program()},
     ["export", "p.json", "--format", "grbl", "--out", UNWRITABLE + "/o.gcode"]),
    ("6-planar-unwritable", {}, ["planar", EXAMPLE_MESH, "--plane", "z=40", "--plane", "x=0",
                                 "--out", UNWRITABLE + "/design"]),
    # a copy of /dev/full in the test's folder: were it replaced, the machine's own is not
    ("6-out-device", {"p.json": _program(), "full": "DEVICE"}, ["export", "p.json", "--format", "grbl", "--out", "full"]),
    ("6-out-fifo", {"p.json": _program(), "fifo": "FIFO"}, ["export", "p.json", "--format", "grbl", "--out", "fifo"]),
    ("6-out-is-input", {"m.obj": _cube_obj(True)}, ["slice", "m.obj", "--plane", "z=10", "--out", "m.obj"]),
    ("6-out-is-input-other-spelling", {"m.obj": _cube_obj(True), "link.obj": "LINK m.obj"},
     ["slice", "m.obj", "--plane", "z=10", "--out", "./link.obj"]),
    ("6-export-out-is-input", {"p.json": _program()}, ["export", "p.json", "--format", "grbl", "--out", "p.json"]),
    ("6-planar-out-holds-input", {"design.FCStd": b"PK"}, ["planar", "design.FCStd", "--plane", "z=1", "--out", "."]),
    ("6-fit-out-is-input", {"w.json": json.dumps([[0, 0], [50, 0], [50, 50]])}, ["fit", "w.json", "--out", "w.json"]),
    ("6-fit-program-unwritable", {"w.csv": "0,0\n50,0\n50,50\n"},
     ["fit", "w.csv", "--out", "f.json", "--program", UNWRITABLE + "/g.json"]),
    ("6-fit-program-is-out", {"w.csv": "0,0\n50,0\n50,50\n"}, ["fit", "w.csv", "--out", "f.json", "--program", "f.json"]),
    # 7: resource bounds
    ("7-arc-huge", {"p.json": _program(steps=[{"op": "feed", "length": 20.0},
                                              {"op": "arc", "length": 1e12, "angle": 1e9}, {"op": "cut"}])},
     ["export", "p.json", "--format", "grbl", "--out", "o.gcode"]),
    ("7-bend-angle-huge", {"p.json": _program(steps=[{"op": "feed", "length": 20.0},
                                                     {"op": "bend", "angle": 1e9}, {"op": "cut"}])},
     ["export", "p.json", "--format", "grbl", "--out", "o.gcode"]),
    ("7-svg-use-bomb", {"w.svg": _use_bomb()}, ["fit", "w.svg", "--out", "o.json"]),
    ("7-svg-far-curve", {"w.svg": _svg("M0,0 Q 1e12,1e12 1e12,0")}, ["fit", "w.svg", "--out", "o.json"]),
    ("7-svg-long-curve", {"w.svg": _svg("M0,0 " + "Q 90000,90000 90000,0 Q 0,-90000 0,0 " * 20)},
     ["fit", "w.svg", "--out", "o.json"]),
    ("7-spacing-too-fine", {"m.obj": _cube_obj(True).replace(" 20", " 900000")},
     ["slice", "m.obj", "--plane", "z=450000", "--spacing", "0.001", "--out", "o.json"]),
    ("7-text-too-large", {"w.csv": "SPARSE %d" % (300 << 20)}, ["fit", "w.csv", "--out", "o.json"]),
    ("7-csv-far-point", {"w.csv": "0,0\n50,0\n1e300,50\n"}, ["fit", "w.csv", "--out", "o.json"]),
    ("7-svg-too-many-samples", {"w.svg": _svg(" ".join(["M0,0 Q 90000,90000 90000,0"] * 16))},
     ["fit", "w.svg", "--out", "o.json"]),
    # 8: malformed files
    ("8-csv-binary", {"w.csv": bytes(range(128, 256)) * 4}, ["fit", "w.csv", "--out", "o.json"]),
    ("8-obj-line-index-0", {"w.obj": TRIANGLE + "l 0 1 2\n"}, ["fit", "w.obj", "--out", "o.json"]),
    ("8-obj-line-out-of-range", {"w.obj": TRIANGLE + "l 1 2 9\n"}, ["fit", "w.obj", "--out", "o.json"]),
    ("8-json-deep", {"w.json": "[" * 100000 + "]" * 100000}, ["fit", "w.json", "--out", "o.json"]),
    ("8-program-deep", {"p.json": "[" * 100000 + "]" * 100000},
     ["export", "p.json", "--format", "grbl", "--out", "o.gcode"]),
    ("8-machine-profile-deep", {"w.csv": "0,0\n50,0\n50,50\n", "m.json": "{\"a\":" * 100000 + "1" + "}" * 100000},
     ["fit", "w.csv", "--machine", "m.json", "--out", "o.json"]),
    ("8-svg-deep-groups", {"w.svg": _deep_svg()}, ["fit", "w.svg", "--out", "o.json"]),
    ("8-program-binary", {"p.json": bytes(range(128, 256))}, ["export", "p.json", "--format", "grbl", "--out", "o.gcode"]),
    # 10: numbers and flags
    ("10-window-nan", {}, ["planar", EXAMPLE_MESH, "--plane", "z=40", "--plane", "x=0", "--window", "nan", "--out", "d"]),
    ("10-window-negative", {}, ["planar", EXAMPLE_MESH, "--plane", "z=40", "--plane", "x=0", "--window", "-1",
                                "--out", "d"]),
    ("10-friction-inf", {}, ["planar", EXAMPLE_MESH, "--plane", "z=40", "--plane", "x=0", "--friction", "inf",
                             "--out", "d"]),
    ("10-spacing-nan", {}, ["slice", EXAMPLE_MESH, "--plane", "z=40", "--spacing", "nan", "--out", "o.json"]),
    ("10-eps-nan", {"w.csv": "0,0\n50,0\n50,50\n"}, ["fit", "w.csv", "--eps", "nan", "--out", "o.json"]),
    ("10-scale-inf", {"w.csv": "0,0\n50,0\n50,50\n"}, ["fit", "w.csv", "--scale", "inf", "--out", "o.json"]),
    ("7-scale-far", {"w.csv": "0,0\n50,0\n50,50\n"}, ["fit", "w.csv", "--scale", "1e300", "--out", "o.json"]),
    ("10-negative-diameter", {"p.json": _program(wire={"material": "steel-3mm", "diameter": -3.0})},
     ["export", "p.json", "--format", "grbl", "--out", "o.gcode"]),
    ("10-fractional-tuned-step", {"p.json": _program(tuned=[{"step": 1.5, "machine_angle": 92.0,
                                                            "target_angle": 90.0}])},
     ["export", "p.json", "--format", "grbl", "--out", "o.gcode"]),
    ("10-closed-yes", {"w.json": json.dumps({"points": SQUARE, "closed": "yes"})},
     ["fit", "w.json", "--out", "o.json"]),
    ("10-contour-closed-number", {"w.json": json.dumps({"contours": [{"id": 1, "closed": 1,
                                                                      "points": SQUARE}]})},
     ["fit", "w.json", "--out", "o.json"]),
]

# what each refusal must say (a fragment of its one line): the reason, not some later failure
REASON = {
    "4-off-words": "expected a whole number, got 'foo'", "4-off-empty": "no vertex and face counts",
    "4-off-binary-junk": "not a text file", "4-off-count": "1000000000 vertices is not a possible count",
    "4-off-index": "vertex index 7 is out of range", "4-ply-count": "1000000000 vertex is not a possible count",
    "4-ply-index": "vertex index 9 is out of range", "4-ply-header": "expected a whole number, got 'abc'",
    "4-stl-count": "promises 1000000 triangles", "4-stl-text": "1 facets need 3 vertex lines",
    "4-obj-face-index-0": "vertex index 0 does not exist", "4-bms-junk": "not a FreeCAD binary mesh", "4-obj-face-out-of-range": "vertex index 9 is out of range",
    "4-obj-far-vertex": "beyond 1e\\+06 mm", "5-normal-overflow": "normal holds 1e\\+300",
    "5-offset-infinite": "offset holds inf", "5-offset-nan": "cannot read plane 'z=nan'",
    "5-origin-far": "origin holds 1e\\+300",
    "6-slice-unwritable": "cannot write /sys/o.json", "6-fit-unwritable": "cannot write /sys/o.json",
    "6-export-unwritable": "cannot write /sys/o.gcode", "6-planar-unwritable": "cannot create folder /sys/design",
    "6-out-device": "not a regular file", "6-out-fifo": "not a regular file",
    "6-out-is-input": "it is the input", "6-out-is-input-other-spelling": "it is the input",
    "6-export-out-is-input": "it is the input", "6-fit-out-is-input": "it is the input",
    "6-fit-program-unwritable": "cannot write /sys/g.json", "6-fit-program-is-out": "give each its own file",
    "7-arc-huge": "more than the 1e\\+06 mm", "7-bend-angle-huge": "beyond the 360 deg",
    "7-svg-use-bomb": "expands to more than 100000 elements", "7-svg-far-curve": "beyond 1e\\+06 mm",
    "7-svg-long-curve": "more than the 1e\\+06 mm", "7-csv-far-point": "beyond 1e\\+06 mm",
    "7-svg-too-many-samples": "makes more than 1000000 points", "7-spacing-too-fine": "more than the 1000000 allowed",
    "7-text-too-large": "300 MB, more than the 256 MB", "7-scale-far": "scaled by 1e\\+300: a coordinate", "6-planar-out-holds-input": "it is the input",
    "8-csv-binary": "not a text file", "8-obj-line-index-0": "OBJ numbers vertices from 1",
    "8-obj-line-out-of-range": "uses vertex 9, but the file has 3", "8-json-deep": "nests lists or objects too deeply",
    "8-program-deep": "nests lists or objects too deeply", "8-machine-profile-deep": "nests lists or objects too deeply",
    "8-svg-deep-groups": "nests elements more than 200 deep", "8-program-binary": "not a text file",
    "10-window-nan": "--window: expected a positive finite number", "10-window-negative": "--window: expected a positive",
    "10-friction-inf": "--friction: expected a finite number", "10-spacing-nan": "point spacing must be a number of at least",
    "10-eps-nan": "epsilon must be a positive number of mm, got nan", "10-scale-inf": "--scale: expected a positive finite",
    "10-negative-diameter": "diameter must not be negative", "10-fractional-tuned-step": "must be a whole step number",
    "10-closed-yes": '"closed" must be true or false', "10-contour-closed-number": '"closed" must be true or false',
}


def _make(folder, files):
    for name, content in files.items():
        path = os.path.join(folder, name)
        if content == "FIFO":
            os.mkfifo(path)
        elif content == "DEVICE":
            try:
                os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 7))   # what /dev/full is
            except PermissionError:
                pytest.skip("making a device node needs root")
        elif isinstance(content, str) and content.startswith("SPARSE "):
            with open(path, "wb") as out:
                out.truncate(int(content[7:]))   # a large file that takes no disk space
        elif isinstance(content, str) and content.startswith("LINK "):
            os.symlink(content[5:], path)
        else:
            with open(path, "wb") as out:
                out.write(content.encode() if isinstance(content, str) else content)


def _state(folder):
    """Every entry of the folder (and of the unwritable one) with the hash of what it holds."""
    state = {}
    for name in sorted(os.listdir(folder)):
        path = os.path.join(folder, name)
        if os.path.islink(path) or not os.path.isfile(path):
            state[name] = os.path.islink(path) or os.path.isdir(path) or "special"
        elif os.path.getsize(path) > 100 << 20:
            state[name] = (os.path.getsize(path), os.stat(path).st_mtime_ns)
        else:
            with open(path, "rb") as handle:
                state[name] = hashlib.sha256(handle.read()).hexdigest()
    state["/sys"] = sorted(os.listdir(UNWRITABLE))
    return state


def _bounded():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BOUND, MEMORY_BOUND))


def run_bounded(args, cwd):
    """(exit code, stdout, stderr, seconds) of ./wirewb in a child limited in memory and time."""
    start = time.monotonic()
    try:
        proc = subprocess.run([os.path.join(ROOT, "wirewb")] + args, cwd=cwd, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, timeout=TIME_BOUND, preexec_fn=_bounded,
                              stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        pytest.fail("did not finish within %g s: %s" % (TIME_BOUND, args))
    return proc.returncode, proc.stdout.decode(), proc.stderr.decode("utf-8", "replace"), \
        time.monotonic() - start


def test_every_case_names_its_reason():
    assert sorted(REASON) == sorted(c[0] for c in CASES)


@pytest.mark.parametrize("case, files, args", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_refused_in_one_line(tmp_path, freecad, case, files, args):
    _make(str(tmp_path), files)
    before = _state(str(tmp_path))
    code, stdout, stderr, _ = run_bounded(args, str(tmp_path))
    assert "Traceback" not in stderr + stdout
    assert code == 2, (code, stdout, stderr)
    assert len(stderr.strip().splitlines()) == 1, stderr
    assert stderr.startswith("wirewb %s: error: " % args[0]), stderr
    assert re.search(REASON[case], stderr), stderr
    assert _state(str(tmp_path)) == before


# ---------------------------------------------------------------- 9: merged vertices, shells

def _contours(tmp_path, mesh_name, content, planes):
    path = tmp_path / mesh_name
    path.write_text(content) if isinstance(content, str) else path.write_bytes(content)
    out = tmp_path / (mesh_name + ".json")
    args = ["slice", str(path)] + sum((["--plane", p] for p in planes), []) + ["--out", str(out)]
    code, stdout, stderr, _ = run_bounded(args, str(tmp_path))
    assert code == 0, stderr
    return json.loads(out.read_text()), stdout


def _stl(obj_text):
    vertices = [list(map(float, l.split()[1:])) for l in obj_text.splitlines() if l.startswith("v ")]
    faces = [[int(i) - 1 for i in l.split()[1:]] for l in obj_text.splitlines() if l.startswith("f ")]
    lines = ["solid cube"]
    for face in faces:
        lines += ["facet normal 0 0 0", "outer loop"] + ["vertex %g %g %g" % tuple(vertices[i]) for i in face] + \
            ["endloop", "endfacet"]
    return "\n".join(lines + ["endsolid cube"]) + "\n"


@pytest.mark.parametrize("mesh_name, content", [
    ("unshared.obj", _cube_obj(False)), ("shared.obj", _cube_obj(True)), ("cube.stl", _stl(_cube_obj(True))),
    ("unshared.off", "OFF\n36 12 0\n" + "".join(l[2:] + "\n" for l in _cube_obj(False).splitlines() if l[0] == "v")
     + "".join("3 %d %d %d\n" % (3 * k, 3 * k + 1, 3 * k + 2) for k in range(12))),
])
def test_every_mesh_format_slices_alike_with_or_without_shared_vertices(tmp_path, freecad, mesh_name, content):
    data, _ = _contours(tmp_path, mesh_name, content, ["z=10", "x=10"])
    assert [c["closed"] for c in data["contours"]] == [True, True]
    square = {(0.0, 0.0), (20.0, 0.0), (20.0, 20.0), (0.0, 20.0)}
    assert square <= {(round(p[0], 9), round(p[1], 9)) for p in data["contours"][0]["points"]}
    assert len(data["crossings"]) == 2
    assert not any("coincide" in w for w in data["warnings"])


def test_freecads_own_binary_mesh_passes_its_check_and_slices(tmp_path, freecad):
    import Mesh
    Mesh.Mesh(EXAMPLE_MESH).write(str(tmp_path / "blob.bms"))
    from_bms, _ = _contours(tmp_path, "blob.bms", (tmp_path / "blob.bms").read_bytes(), ["z=40", "x=0"])
    from_obj, _ = _contours(tmp_path, "blob.obj", open(EXAMPLE_MESH).read(), ["z=40", "x=0"])
    assert [len(c["points"]) for c in from_bms["contours"]] == [len(c["points"]) for c in from_obj["contours"]]
    assert len(from_bms["crossings"]) == len(from_obj["crossings"]) == 2


def test_two_copies_of_a_shell_are_sliced_once_and_reported(tmp_path, freecad):
    shell = _cube_obj(True)
    again = "".join("f %d %d %d\n" % tuple(int(i) + 8 for i in l.split()[1:])
                    for l in shell.splitlines() if l.startswith("f "))
    vertices = "".join(l + "\n" for l in shell.splitlines() if l.startswith("v "))
    data, stdout = _contours(tmp_path, "twice.obj", shell + vertices + again, ["z=10", "x=10"])
    assert [c["closed"] for c in data["contours"]] == [True, True] and len(data["crossings"]) == 2
    assert "12 triangles repeat others: the mesh has overlapping shells" in stdout
    assert not any("non-manifold" in w for w in data["warnings"])


def test_two_coincident_shells_are_reported(tmp_path, freecad):
    shell = _cube_obj(True)
    moved = "".join("f %d %d %d\n" % tuple(int(i) + 8 for i in l.split()[1:])
                    for l in shell.splitlines() if l.startswith("f "))
    shifted = "".join("v %.12f %.12f %.12f\n" % tuple(float(x) + 1e-9 for x in l.split()[1:])
                      for l in shell.splitlines() if l.startswith("v "))
    doubled = shell + shifted + moved    # a second cube a nanometre off the first
    data, stdout = _contours(tmp_path, "doubled.obj", doubled, ["z=10"])
    assert len(data["contours"]) == 2
    assert any("contours 1 and 2 of plane 1 coincide" in w for w in data["warnings"]), data["warnings"]
    assert "coincide" in stdout


# --------------------------------------------------------------------------- no NaN in JSON

def test_a_wire_of_more_than_a_million_points_is_refused(tmp_path):
    from WireWorkbench.errors import WireWBError
    from WireWorkbench.geometry.wire_io import read_wires
    path = tmp_path / "many.json"
    path.write_text(json.dumps([[k, k % 2] for k in range(1_000_001)]))
    with pytest.raises(WireWBError, match="1000001 points exceed the limit of 1000000"):
        read_wires(str(path))


def test_json_is_written_without_nan(tmp_path):
    from WireWorkbench.errors import WireWBError
    from WireWorkbench.fileio import write_json
    target = tmp_path / "report.json"
    with pytest.raises(WireWBError, match="not a finite number"):
        write_json({"window_mm": float("nan")}, str(target))
    assert os.listdir(str(tmp_path)) == []


def test_fit_writes_both_files_when_both_can_be_written(tmp_path, freecad):
    (tmp_path / "w.csv").write_text("0,0\n50,0\n50,50\n")
    code, _, stderr, _ = run_bounded(["fit", "w.csv", "--out", "f.json", "--program", "g.json"], str(tmp_path))
    assert code == 0, stderr
    assert json.loads((tmp_path / "g.json").read_text())["format"] == "wirewb-bend-program"
    assert json.loads((tmp_path / "f.json").read_text())["program"]["steps"]


# ------------------------------------------------ the checks themselves, without the CLI

@pytest.mark.parametrize("name", ["airplane.ply", "blub_fish.obj", "bob.obj", "bunny_8k.obj", "cow.off",
                                  "cow_pinch_vertex.obj", "duck.obj", "sphere.ply", "spot.obj", "teddy.obj",
                                  "torus.stl", "truck.obj"])
def test_every_real_mesh_passes_the_file_check(name):
    from conftest import shared_path
    from WireWorkbench.geometry.mesh_files import check_mesh_file
    check_mesh_file(shared_path("meshes", name))     # raises on a false refusal


def test_a_binary_ply_is_walked_to_its_face_indices(tmp_path):
    from WireWorkbench.errors import WireWBError
    from WireWorkbench.geometry.mesh_files import check_ply
    vertices = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    good, bad = tmp_path / "good.ply", tmp_path / "bad.ply"
    good.write_bytes((PLY_HEADER % ("binary_little_endian", 3, 1)).encode() + vertices + struct.pack("<B3i", 3, 0, 1, 2))
    bad.write_bytes((PLY_HEADER % ("binary_little_endian", 3, 1)).encode() + vertices + struct.pack("<B3i", 3, 0, 1, 5))
    check_ply(str(good))
    with pytest.raises(WireWBError, match="face 0: vertex index 5 is out of range"):
        check_ply(str(bad))


@settings(max_examples=60, deadline=None)
@given(st.integers(3, 12), st.integers(1, 30), st.randoms(use_true_random=False))
def test_merging_keeps_every_triangle_where_it_was(distinct, count, rng):
    """A triangle soup over a few positions, each corner its own vertex: the merged mesh has one
    vertex per position, and every triangle with three distinct positions is kept, in place."""
    from WireWorkbench.geometry.mesh_files import merge_coincident_vertices
    positions = np.array([[rng.uniform(-5, 5) for _ in range(3)] for _ in range(distinct)])
    assume(len(np.unique(positions, axis=0)) == distinct)   # hypothesis's random may repeat a value
    corners = np.array([[rng.randrange(distinct) for _ in range(3)] for _ in range(count)])
    soup = positions[corners].reshape(-1, 3)
    points, triangles = merge_coincident_vertices(soup, np.arange(len(soup)).reshape(-1, 3))
    assert len(np.unique(points, axis=0)) == len(points) == len(np.unique(corners[:, :].ravel()))
    whole = [c for c in corners if len(set(c)) == 3]
    assert np.array_equal(points[triangles], positions[np.array(whole).reshape(-1, 3)]) if whole \
        else len(triangles) == 0


@settings(max_examples=40, deadline=None)
@given(st.integers(3, 40), st.integers(0, 39), st.floats(1e-3, 1.0))
def test_coincident_loops_are_found_whatever_their_start(count, shift, gap):
    """A circle and the same circle started elsewhere coincide; moved off by `gap` they do not."""
    from WireWorkbench.geometry.mesh_files import coincident_loops
    from WireWorkbench.geometry.slicing import Loop
    angles = np.linspace(0, 2 * np.pi, count, endpoint=False)
    circle = np.column_stack([10 * np.cos(angles), 10 * np.sin(angles), np.zeros(count)])
    same = Loop(np.roll(circle, shift % count, axis=0)[::-1], True)
    moved = Loop(circle + [gap, 0, 0], True)
    assert coincident_loops([Loop(circle, True), same, moved], 1e-6) == [(0, 1)]
