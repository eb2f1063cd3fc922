"""The planar report says, per wire, whether the 2D bender makes its bend program as designed or
which points must be tuned (Tune-It's search on the planar pipeline's rest programs), and each
verdict holds in an independent replay (wirewb_tune_support.brute_force_collisions)."""
import copy
import json

import pytest

from test_wirewb_planar_wires_cli import sphere_arguments
from wirewb_tune_support import brute_force_collisions
from WireWorkbench.cli import main
from WireWorkbench.tuneit.planar_wires import check_machine_bending
from WireWorkbench.fabrication import bend_program
from WireWorkbench.planar.report import machine_bending_lines, report_lines
from WireWorkbench.profiles import load_machine
from WireWorkbench.tuneit.machine_model import machine_model
from WireWorkbench.tuneit.simulation import Simulator
from WireWorkbench.tuneit.tuning import MIN_TUNE_DEG

VERDICT_KEYS = {"as_designed", "collision", "tuned_points", "collision_free", "untunable"}


@pytest.fixture(scope="module")
def sphere_run(tmp_path_factory):
    pytest.importorskip("WireWorkbench.cad.slicing")
    from WireWorkbench.cad.freecad_env import import_freecad
    import_freecad()
    out = tmp_path_factory.mktemp("sphere")
    assert main(sphere_arguments(out) + ["--machine", "diwire"]) == 0
    return out, json.loads((out / "report.json").read_text())


def sampled_clearances(program):
    """(body, self) clearances of a program on the DIWire-like bender by plain sampling."""
    return brute_force_collisions(program, machine_model("diwire"), spacing=1.0, turn_step_deg=0.5,
                                  slide_step=1.0)


def test_every_wire_has_a_verdict_in_the_report_and_its_text(sphere_run):
    out, report = sphere_run
    assert report["machine"] == "diwire" and len(report["wires"]) == 4
    lines = report_lines(report)
    for wire in (w for w in report["wires"] if not w["refused"]):   # the refused get no program
        check = wire["machine_bending"]
        assert VERDICT_KEYS <= set(check)
        assert check["as_designed"] or check["collision_free"] or check["untunable"]
        line = next(text for text in lines if text.startswith("contour %d on diwire: " % wire["id"]))
        for point in check["tuned_points"]:   # where, and both angles, for the person who bends back
            assert "bend %d at %.1f mm, machine %.1f deg, design %.1f deg" % (
                point["bend"], point["s"], point["machine_angle"], point["target_angle"]) in line
    # these closed loops swing their made part through the housing as designed: each needs tuning
    assert all(not w["machine_bending"]["as_designed"] and w["machine_bending"]["tuned_points"]
               for w in report["wires"] if not w["refused"])


def test_each_verdict_holds_in_an_independent_replay(sphere_run):
    out, report = sphere_run
    model = machine_model("diwire")
    for wire in (w for w in report["wires"] if not w["refused"]):
        check = wire["machine_bending"]
        designed = bend_program.load(str(out / wire["files"]["program"]))
        body, _ = sampled_clearances(designed)
        found = Simulator(designed, model).run()
        if check["as_designed"]:
            assert found is None and body > 0.0
            continue
        assert found is not None and found.describe(designed) == check["collision"]
        assert body < 0.0                    # the sampled replay sees the designed wire hit too
        made = copy.deepcopy(designed)       # the machine's program: tuned angles at the tuned steps
        for point in check["tuned_points"]:
            assert designed.steps[point["step"]].angle == pytest.approx(point["target_angle"])
            assert abs(point["machine_angle"] - point["target_angle"]) >= MIN_TUNE_DEG - 1e-9
            made.steps[point["step"]].angle = point["machine_angle"]
        assert Simulator(made, model).run() is None     # a fresh replay of the tuned program
        body, own = sampled_clearances(made)
        assert body > 0.0 and own > 0.0


def test_a_machine_without_body_solids_is_said_not_simulated():
    keys = {"wires": [{"id": 1}]}
    program = bend_program.BendProgram(steps=[bend_program.Step("feed", length=30.0),
                                              bend_program.Step("cut")], diameter=3.0)
    check_machine_bending(keys, {1: program}, load_machine("diwire-original"))
    assert "machine_bending" not in keys["wires"][0]
    [line] = machine_bending_lines(keys)
    assert line.startswith("machine bending not simulated: ") and "\"simulation\"" in line
