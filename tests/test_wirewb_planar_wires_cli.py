"""wirewb planar with the wires stage: the issue's CLI contract on a real mesh, its files, its errors."""
import json
import os

import numpy as np
import pytest
from scipy.optimize import nnls

from conftest import shared_path
from WireWorkbench.cli import main
from WireWorkbench.tuneit.planar_wires import made_entries
from WireWorkbench.fabrication import bend_program
from WireWorkbench.planar.generate import general_planes

WIRE_KEYS = {"id", "length", "bends", "max_deviation", "max_rest_angle", "max_torque_ratio", "cut_gap",
             "target", "rest"}
CONTACT_KEYS = {"crossing", "point", "normal_bottom", "pyramid", "force"}


def sphere_arguments(out):
    from WireWorkbench.cad.shapes import load_shape_file
    path = shared_path("meshes", "sphere.ply")
    _, (points, _) = load_shape_file(path)
    arguments = ["planar", path, "--spacing", "4", "--out", str(out)]
    for plane in general_planes(points.min(axis=0), points.max(axis=0), 4):
        arguments += ["--plane", "origin=%s normal=%s" % (",".join(map(repr, plane.origin.tolist())),
                                                          ",".join(map(repr, plane.normal.tolist())))]
    return arguments


# the default cuts of sphere.ply's contours 1 and 4, from which the preload closes their rest
# shapes tighter than their target loops: the ends run past each other (the run repairs them)
REFUSING_CUTS = ["--cut", "1:491.0", "--cut", "4:496.1"]


PROGRAMS_BUILT = []   # the name of each bend program sphere_run built


@pytest.fixture(scope="module")
def sphere_run(tmp_path_factory):
    pytest.importorskip("WireWorkbench.cad.slicing")
    from WireWorkbench.cad.freecad_env import import_freecad
    from WireWorkbench.fabrication import rest_templates
    import_freecad()
    out = tmp_path_factory.mktemp("sphere")
    build = rest_templates.bend_program

    def counted(*args, **kwargs):
        program = build(*args, **kwargs)
        PROGRAMS_BUILT.append(program.name)
        return program
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(rest_templates, "bend_program", counted)
        assert main(sphere_arguments(out) + ["--machine", "diwire", "--torque-fraction", "0.6"]) == 0
    return out, json.loads((out / "report.json").read_text())


def test_each_wire_program_is_built_once(sphere_run):
    # played on the machine's simulator and written to programs/: the same program, built once
    _, report = sphere_run
    assert sorted(PROGRAMS_BUILT) == sorted("contour %d" % wire["id"] for wire in made_entries(report["wires"]))


def test_the_report_keeps_the_issue_contract(sphere_run):
    out, report = sphere_run
    assert {"wires", "contacts", "gravity_factor", "margin", "timings"} <= set(report)
    assert {"layering", "shape", "forces", "gravity", "rest", "capacity"} <= set(report["timings"])
    assert report["stable"] and report["layering_stable"]
    assert report["gravity_factor"] > 1.0 and report["margin"] < 1000
    for wire in report["wires"]:
        assert WIRE_KEYS <= set(wire)
        assert len(wire["target"]) == len(wire["rest"]) and len(wire["rest"][0]) == 2
        assert wire["max_torque_ratio"] <= 0.6 + 1e-6 and wire["max_rest_angle"] <= 135.0
        for key in ("svg", "dxf") + (() if wire["refused"] else ("program",)):
            assert os.path.exists(out / wire["files"][key])
    active = [c for c in report["contacts"] if c["active"]]
    assert active and all(CONTACT_KEYS <= set(c) for c in active)
    for contact in active:                   # the preload lies in the pyramid on the bottom wire
        pyramid = np.array(contact["pyramid"])
        _, residual = nnls(pyramid.T, np.array(contact["force"]))
        assert residual <= 1e-6 * max(np.linalg.norm(contact["force"]), 1e-9)
        assert np.all(np.array(contact["normal_bottom"]) @ pyramid.T > 0)
    json.dumps(report)


def test_structure_json_holds_the_target_polylines(sphere_run):
    out, report = sphere_run
    structure = json.loads((out / "structure.json").read_text())
    contours = {c["id"]: np.array(c["points"]) for c in structure["contours"]}
    for wire in report["wires"]:             # the report's target is the same polyline, from the cut
        target = np.array(wire["target"])
        assert all(np.min(np.linalg.norm(contours[wire["id"]] - p, axis=1)) < 1e-9 for p in target)
    for crossing in structure["crossings"]:
        a, b = crossing["contours"]
        r, s = crossing["vertices"]
        assert np.linalg.norm(contours[a][r] - contours[b][s]) <= 1e-9 * 500
    for points in contours.values():
        assert np.linalg.norm(np.roll(points, -1, axis=0) - points, axis=1).min() >= 15.0 - 1e-6


def test_programs_replay_the_rest_shapes_and_export_everywhere(sphere_run, tmp_path):
    from WireWorkbench.cli.export_cmd import export_all
    out, report = sphere_run
    for wire in made_entries(report["wires"]):
        program = bend_program.load(str(out / wire["files"]["program"]))
        replayed = bend_program.replay(program).points[:, :2]
        rest = np.array(wire["rest"])
        # the same polyline up to a rigid motion: compare edge lengths and turning angles
        assert np.allclose(np.linalg.norm(np.diff(replayed, axis=0), axis=1),
                           np.linalg.norm(np.diff(rest, axis=0), axis=1))
        assert np.linalg.norm((replayed[-1] - replayed[0])) == pytest.approx(wire["cut_gap"], abs=1e-6)
        assert min(s.length for s in program.steps if s.op == "feed") >= 15.0 - 1e-6
        exported = export_all(str(out / wire["files"]["program"]), str(tmp_path), "m%d" % wire["id"])
        # all but the HTM sketch, whose uninitialised 'int sign' makes most bend angles unsafe
        assert len(exported["files"]) == 5 and set(exported["refused"]) == {"htm"}
        assert "'int sign' never set" in exported["refused"]["htm"]


def _own_clearances(report):
    """Per wire: (first self crossing of the rest polyline by plain segment pairs, self clearance
    of its bend program in the sampled replay): two computations apart from the report's."""
    from wirewb_tune_support import brute_force_collisions
    from WireWorkbench.fabrication import rest_templates
    from WireWorkbench.profiles import load_machine, load_material
    from WireWorkbench.tuneit.machine_model import machine_model
    out = {}
    for wire in report["wires"]:
        program = rest_templates.bend_program(_rest_of(wire), load_machine("diwire"), load_material("steel-3mm"))
        _, own = brute_force_collisions(program, machine_model("diwire"), spacing=1.0, turn_step_deg=5.0,
                                        slide_step=10.0)
        out[wire["id"]] = (_first_self_crossing(np.array(wire["rest"])), own)
    return out


def test_a_self_crossing_rest_shape_is_repaired_by_moving_its_cut(sphere_run, capsys):
    # contours 1 and 4 run into themselves from their default cuts; walked from another vertex of
    # the same stretch the wire has the same moments, so the same preload, and a rest shape
    # whose ends clear each other
    from WireWorkbench.cli.planar_wires import print_summary
    out, report = sphere_run
    assert [w["id"] for w in report["wires"] if w["repaired"]] == [1, 4]
    assert not any(w["refused"] for w in report["wires"])
    for wire, cut in zip((w for w in report["wires"] if w["repaired"]), REFUSING_CUTS[1::2]):
        assert "from the cut at %s mm" % cut.split(":")[1] in wire["repaired"] and "same stretch" in wire["repaired"]
        assert wire["cut"]["arclength"] != pytest.approx(float(cut.split(":")[1]), abs=1.0)
    clearances = _own_clearances(report)
    for wire in report["wires"]:
        crossing, own = clearances[wire["id"]]
        assert crossing is None and own > 0 and wire["self_clearance"] >= 0
        assert (out / wire["files"]["program"]).exists()
    print_summary(report)
    assert capsys.readouterr().out.count("REPAIRED: contour") == 2


@pytest.fixture(scope="module")
def refused_run(tmp_path_factory):
    from WireWorkbench.cad.freecad_env import import_freecad
    import_freecad()
    out = tmp_path_factory.mktemp("refused")
    assert main(sphere_arguments(out) + ["--machine", "diwire", "--torque-fraction", "0.6"] + REFUSING_CUTS) == 0
    return out, json.loads((out / "report.json").read_text())


def test_a_rest_shape_that_runs_into_itself_is_refused_and_said(refused_run, sphere_run, capsys):
    # found by the sampled replay of issue 10: on contours 1 and 4 the preload closes the rest
    # shape tighter than its target loop, its ends run past each other and the polyline crosses
    # itself; a bender would have to feed the wire through the wire it has made.  A cut the
    # user put there stays (the repair moves default cuts only), so the wire is refused.
    from WireWorkbench.cli.planar_wires import print_summary
    out, report = refused_run
    refused = [w["id"] for w in report["wires"] if w["refused"]]
    assert refused == [1, 4] and not any(w["repaired"] for w in report["wires"])
    # the repair changed no figure: the same preload holds the same weight with the same margin
    repaired = sphere_run[1]
    assert report["gravity_factor"] == pytest.approx(repaired["gravity_factor"], rel=1e-9)
    assert report["margin"] == pytest.approx(repaired["margin"], rel=1e-9)
    clearances = _own_clearances(report)
    for wire in report["wires"]:
        crossing, own = clearances[wire["id"]]          # second and third computations
        if wire["refused"]:
            assert crossing is not None and wire["self_clearance"] == pytest.approx(-3.0)
            assert own < 0 and "runs into itself" in wire["refused"] and "--cut %d:" % wire["id"] in wire["refused"]
            assert not (out / "programs" / ("%d.json" % wire["id"])).exists() and "program" not in wire["files"]
        else:
            assert crossing is None and wire["self_clearance"] > 0 and own > 0
    print_summary(report)
    assert capsys.readouterr().out.count("REFUSED: contour") == 2
    # the design says it too, on the wires and in the Wires group's report
    from WireWorkbench.cad.freecad_env import import_freecad
    freecad = import_freecad()
    import WireWorkbench.features  # noqa: F401  (the proxies the design's objects use)
    doc = freecad.openDocument(str(out / "design.FCStd"), True)
    try:
        rests = {o.Contour.ContourId: o for o in doc.Objects if getattr(o, "Kind", "") == "Rest"}
        assert sorted(cid for cid, o in rests.items() if o.Refused) == refused
        assert all(o.Label.endswith("(refused)") == bool(o.Refused) for o in rests.values())
        wires = doc.getObject("Wires")
        assert sum(line.startswith("REFUSED: contour") for line in wires.Report) == 2
    finally:
        freecad.closeDocument(doc.Name)


def _first_self_crossing(points):
    """(i, j) of the first two non-adjacent edges that cross, or None."""
    for i in range(len(points) - 1):
        for j in range(i + 2, len(points) - 1):
            a, b, c, d = points[i], points[i + 1], points[j], points[j + 1]
            den = np.cross(b - a, d - c)
            if abs(den) > 1e-15:
                t, u = np.cross(c - a, d - c) / den, np.cross(c - a, b - a) / den
                if 0 <= t <= 1 and 0 <= u <= 1:
                    return i, j
    return None


def _rest_of(wire):
    from WireWorkbench.planar.rest_shape import RestShape, signed_turns
    rest = np.array(wire["rest"])
    return RestShape(wire["id"], wire["cut"]["vertex"], np.arange(len(rest)), rest, rest,
                     np.linalg.norm(np.diff(rest, axis=0), axis=1), signed_turns(rest), signed_turns(rest),
                     np.zeros(len(rest)), wire["cut_gap"], {})


def test_drawings_number_every_bend(sphere_run):
    import ezdxf
    import svgelements
    out, report = sphere_run
    for wire in report["wires"]:
        svg = svgelements.SVG.parse(str(out / wire["files"]["svg"]))
        circles = [e for e in svg.elements() if isinstance(e, svgelements.Circle)]
        numbers = sorted(int(e.text) for e in svg.elements() if isinstance(e, svgelements.Text)
                         and e.text.isdigit())
        assert len(circles) == len(wire["rest"]) - 2 and numbers == list(range(1, len(wire["rest"]) - 1))
        doc = ezdxf.readfile(str(out / wire["files"]["dxf"]))
        rest = [e for e in doc.modelspace() if e.dxftype() == "LWPOLYLINE" and e.dxf.layer == "REST"]
        assert len(rest) == 1 and np.allclose(np.array(rest[0].get_points("xy")), wire["rest"])
        assert sum(1 for e in doc.modelspace() if e.dxftype() == "CIRCLE") == len(wire["rest"]) - 2


def test_a_moved_cut_and_the_options_errors(sphere_run, tmp_path, capsys):
    out, report = sphere_run
    wire = report["wires"][0]
    moved = tmp_path / "moved"
    at = (wire["cut"]["arclength"] + 0.5 * wire["length"]) % wire["length"]
    assert main(sphere_arguments(moved) + ["--cut", "%d:%g" % (wire["id"], at)]) == 0
    again = json.loads((moved / "report.json").read_text())
    entry = [w for w in again["wires"] if w["id"] == wire["id"]][0]
    assert abs(entry["cut"]["arclength"] - at) < 20.0 and entry["cut"]["vertex"] != wire["cut"]["vertex"]
    for bad, message in ((["--cut", "1-20"], "--cut takes ID:S"), (["--cut", "99:10"], "contour 99"),
                         (["--torque-fraction", "1.5"], "torque-fraction"),
                         (["--machine", "nosuch"], "unknown machine profile")):
        target = tmp_path / ("bad%d" % len(os.listdir(tmp_path)))
        assert main(sphere_arguments(target) + bad) == 2
        assert message in capsys.readouterr().err
        assert not target.exists()


def test_the_shared_mesh_verdict_passes_the_independent_check(sphere_run):
    from independent_contacts import contact_columns, holds_every_load
    out, report = sphere_run
    structure = json.loads((out / "structure.json").read_text())
    contours = {c["id"]: c for c in structure["contours"]}
    points = np.vstack([c["points"] for c in structure["contours"]])
    centre = points.mean(axis=0)
    top = {tuple(c["contours"]): c["top"] for c in report["contacts"] if c["active"]}
    for count in range(2, len(report["assembly_order"]) + 1):
        chosen = report["assembly_order"][:count]
        position = {cid: k for k, cid in enumerate(chosen)}
        wires = [(np.array(contours[c]["points"]), contours[c]["closed"],
                  np.array(contours[c]["plane"]["normal"])) for c in chosen]
        crossings = []
        for crossing in structure["crossings"]:
            a, b = crossing["contours"]
            if a in position and b in position:
                outward = np.cross(wires[position[a]][2], wires[position[b]][2])
                outward /= np.linalg.norm(outward)
                point = np.array(crossing["point"])
                outward = outward if (point - centre) @ outward >= 0 else -outward
                crossings.append((position[a], crossing["vertices"][0], position[b], crossing["vertices"][1],
                                  point, -outward if top[(a, b)] == b else outward))
        assert holds_every_load(contact_columns(wires, crossings, 0.32), count, count == 2)


def test_the_design_shows_the_wires_as_made(sphere_run, freecad):
    # the assembly steps drew the layering's rigidly turned V's (saw teeth at the crossings);
    # now they are the target shapes, which the design holds as features too
    out, report = sphere_run
    doc = freecad.openDocument(str(out / "design.FCStd"))
    try:
        steps = {o.Contour.ContourId: o for o in doc.Objects if o.Name.startswith("AssemblyStep")}
        targets = {o.Contour.ContourId: o for o in doc.Objects if o.Name.startswith("TargetShape")}
        assert len([o for o in doc.Objects if o.Name.startswith("RestShape")]) == len(report["wires"])
        for wire in report["wires"]:
            step = np.array([tuple(v) for v in steps[wire["id"]].Points])
            target = np.array([tuple(v) for v in targets[wire["id"]].Points])
            assert step.shape == target.shape and np.abs(step - target).max() <= 1e-9
            edges = np.linalg.norm(np.roll(step, -1, axis=0) - step, axis=1)
            assert edges.min() >= 15.0 - 1e-6       # the machine's feeds: no teeth shorter than l_min
    finally:
        freecad.closeDocument(doc.Name)


def test_a_failure_after_the_wires_are_made_leaves_the_folder_as_it_was(tmp_path, monkeypatch, capsys):
    """design.FCStd, structure.json, report.json and the wires' files are written together or
    not at all: here the DXF writer fails after the whole pipeline ran (as a full disk would)."""
    pytest.importorskip("WireWorkbench.cad.slicing")
    from WireWorkbench.errors import WireWBError
    from WireWorkbench.fabrication import rest_templates

    def failing_dxf(*args):
        raise WireWBError("cannot write the DXF: no space left on device")

    out = tmp_path / "out"
    out.mkdir()
    (out / "report.json").write_text("an earlier run's report")
    monkeypatch.setattr(rest_templates, "dxf", failing_dxf)
    assert main(sphere_arguments(out) + ["--machine", "diwire"]) == 2
    assert "no space left on device" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["report.json"]
    assert (out / "report.json").read_text() == "an earlier run's report"
    fresh = tmp_path / "fresh"
    assert main(sphere_arguments(fresh) + ["--machine", "diwire"]) == 2
    assert not fresh.exists()
