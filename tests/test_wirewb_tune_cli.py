"""`wirewb tune` as scripts use it (the issue's contract), its failures, and the planar-wire check."""
import json
import math
import os

import numpy as np
import pytest

from WireWorkbench.fabrication.bend_program import from_json, replay
from WireWorkbench.tuneit.machine_model import machine_model
from WireWorkbench.tuneit.plan import check_planar_wires
from WireWorkbench.tuneit.simulation import Simulator
from test_wirewb_fit_cli import wirewb
from wirewb_tune_support import brute_force_collisions, square_spiral, trapped_arc

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEART = os.path.join(ROOT, "examples", "curves", "heart.svg")


def write_program(program, path):
    with open(path, "w") as handle:
        json.dump(program.to_json(), handle)
    return path


def check_report(report, program):
    assert set(report) >= {"tuned_points", "collision_free", "search", "optimal", "timings",
                           "human_bending"}
    assert set(report["search"]) >= {"nodes", "cro_calls", "greedy_tuned"}
    assert set(report["timings"]) >= {"fit", "score", "search", "cro"}
    steps = {t.step: t for t in program.tuned}
    assert [p["step"] for p in report["tuned_points"]] == sorted(steps)
    for point in report["tuned_points"]:
        assert set(point) >= {"step", "s", "machine_angle", "target_angle"}
        entry = steps[point["step"]]
        assert program.steps[point["step"]].op == "bend"
        assert math.isclose(program.steps[point["step"]].angle, point["machine_angle"])
        assert math.isclose(entry.target_angle, point["target_angle"])


def test_tune_a_drawing_end_to_end(tmp_path):
    """The built-in heart: fitted, tuned, written; the program replays clear in a fresh
    simulator and by brute force, and bent back it is the fitted wire (1e-6 mm)."""
    out = tmp_path / "heart"
    code, stdout, stderr = wirewb("tune", HEART, "--exact-if-under", 12, "--seed", 3, "--out", out)
    assert code == 0, stderr
    report = json.loads((out / "report.json").read_text())
    program = from_json(json.loads((out / "program.json").read_text()))
    check_report(report, program)
    assert report["collision_free"] is True and report["tuned_points"]
    assert report["optimal"] is not None and report["optimal"] <= len(report["tuned_points"])
    assert report["search"]["greedy_tuned"] >= len(report["tuned_points"])
    model = machine_model("tuneit-desktop")
    assert Simulator(program, model).run() is None
    body, self_gap = brute_force_collisions(program, model)
    assert body > -1e-6 and self_gap > -1e-6
    # bent back by hand: the fitted wire of `wirewb fit`
    code, _, stderr = wirewb("fit", HEART, "--material", "aluminium-1.5mm", "--out", tmp_path / "fit.json")
    assert code == 0, stderr
    fitted = from_json(json.loads((tmp_path / "fit.json").read_text())["program"])
    for entry in program.tuned:
        program.steps[entry.step].angle = entry.target_angle
    assert np.abs(replay(program).points - replay(fitted).points).max() < 1e-6
    assert "tuned" in stdout and "collision-free: True" in stdout


def test_tune_a_bend_program_and_the_human_bending_list(tmp_path):
    path = write_program(square_spiral(6), str(tmp_path / "spiral.json"))
    code, _, stderr = wirewb("tune", path, "--out", tmp_path / "out")
    assert code == 0, stderr
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["untuned_collision"]["kind"] == "body"
    rows = report["human_bending"]
    assert len(rows) == len(report["tuned_points"]) >= 1
    for row in rows:
        assert set(row) >= {"order", "s", "angle_to_bend_to", "direction", "bend_by"}
    assert report["timings"]["fit"] == 0.0


def test_tune_instructions_write_the_human_bending_sheet(tmp_path):
    """--instructions: a summary page and one page per tuned point, each naming its distance
    from the start and the angle to bend to, as the report's human-bending list says."""
    import subprocess
    path = write_program(square_spiral(6), str(tmp_path / "spiral.json"))
    code, stdout, stderr = wirewb("tune", path, "--instructions", "--paper", "letter", "--out", tmp_path / "out")
    assert code == 0, stderr
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    sheet = tmp_path / "out" / "human-bending.pdf"
    text = subprocess.run(["pdftotext", "-layout", str(sheet), "-"], capture_output=True, text=True).stdout
    pages = text.split("\f")[:-1]
    assert len(pages) == 1 + len(report["tuned_points"]) and "human-bending.pdf" in stdout
    for page, row in zip(pages[1:], report["human_bending"]):
        assert "%.1f mm from the start" % row["s"] in page


def test_untunable_wire_exits_1_with_the_message(tmp_path):
    path = write_program(trapped_arc(), str(tmp_path / "trapped.json"))
    code, stdout, stderr = wirewb("tune", path, "--out", tmp_path / "out")
    assert code == 1
    assert "no tuning frees this wire: bend 1 (step 1" in stderr and "Traceback" not in stderr
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["collision_free"] is False and report["failure"]["bend"] == 1
    assert not (tmp_path / "out" / "program.json").exists()


@pytest.mark.parametrize("args, message", [
    (["missing.svg"], "no such file"),
    ([HEART, "--machine", "grbl-bender"], "has no \"simulation\" object"),
    ([HEART, "--machine", "nope"], "unknown machine profile 'nope'"),
    ([HEART, "--omega", "1.5"], "--omega is a probability"),
    ([HEART, "--beam", "0"], "--beam must be at least 1"),
])
def test_user_errors_exit_2_and_write_nothing(tmp_path, args, message):
    out = tmp_path / "out"
    code, _, stderr = wirewb("tune", *args, "--out", out)
    assert code == 2 and message in stderr and "Traceback" not in stderr
    assert not out.exists()


def test_malformed_bend_program_is_a_user_error(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"format": "wirewb-bend-program", "version": 1,
                                "steps": [{"op": "feed", "length": -3}]}))
    code, _, stderr = wirewb("tune", path, "--out", tmp_path / "out")
    assert code == 2 and "length must be positive" in stderr


def test_planar_wires_on_the_2d_bender():
    """Bend programs of planar contours (ellipsoid sections, fitted for the DIWire-like
    bender): a closed loop cannot be finished in the plane (its end swings through the
    incoming wire), so each needs tuned points, which free it; an open arc is made as is."""
    from WireWorkbench.planar.generate import ellipsoid_structure, plane_families
    from WireWorkbench.tuneit.fitting import fit_wire
    radii = (200.0, 150.0, 100.0)
    structure = ellipsoid_structure(radii, plane_families([1, 1], radii))
    programs = {}
    for contour in structure.contours:
        fit = fit_wire(contour.points, True, "diwire", 1.0, diameter=3.0)
        programs["contour %d" % contour.id] = fit.program
    half = structure.contours[0].points[:48]
    programs["open half"] = fit_wire(half, False, "diwire", 1.0, diameter=3.0).program
    rows = {row["wire"]: row for row in check_planar_wires(programs, "diwire", seed=0)}
    assert rows["open half"]["as_designed"] and rows["open half"]["tuned_points"] == []
    for contour in structure.contours:
        row = rows["contour %d" % contour.id]
        assert not row["as_designed"] and row["collision"]
        assert row["collision_free"] and len(row["tuned_points"]) >= 1
