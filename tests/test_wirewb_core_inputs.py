"""Malformed bend programs, profiles and numbers get a message, never a traceback."""
import json
import os

import pytest

from WireWorkbench.errors import WireWBError
from WireWorkbench.fabrication.bend_program import Step, from_json, replay
from WireWorkbench.planar.contact import friction_widening
from WireWorkbench.profiles import BUILTIN, load_machine

GOOD = {"format": "wirewb-bend-program", "version": 1, "units": {"length": "mm", "angle": "deg"},
        "wire": {"material": "steel-3mm", "diameter": 3.0}, "machine": "grbl-bender",
        "steps": [{"op": "feed", "length": 20.0}, {"op": "bend", "angle": 90.0},
                  {"op": "feed", "length": 10.0}, {"op": "cut"}]}


@pytest.mark.parametrize("change, message", [
    ({"wire": "steel"}, '"wire" must be an object'),
    ({"wire": {"diameter": "abc"}}, "wire diameter must be a finite number"),
    ({"machine": 5}, "machine must be text"),
    ({"tuned": "none"}, '"tuned" must be a list'),
    ({"format": "gcode"}, "is not a bend program"),
    ({"version": 2}, "reads version 1"),
    ({"steps": [{"op": "feed", "length": -3}]}, "length must be positive"),
    ({"steps": [{"op": "twist"}]}, "op must be one of"),
])
def test_malformed_programs_name_the_problem(change, message):
    with pytest.raises(WireWBError, match=message.replace("(", r"\(")):
        from_json(dict(GOOD, **change))


def test_replay_of_a_known_program():
    traced = replay(from_json(GOOD))
    assert traced.points[-1].round(9).tolist() == [20.0, 10.0, 0.0]   # 20 along x, turn left, 10 along y
    arc = replay([Step("arc", length=31.41592653589793, angle=180.0)])
    assert abs(arc.points[-1][1] - 20.0) < 1e-9 and abs(arc.points[-1][0]) < 1e-9   # half circle, r = 10


def test_bad_profiles_are_refused(tmp_path, monkeypatch):
    machines = tmp_path / "machines"
    machines.mkdir()
    base = json.loads(open(os.path.join(BUILTIN, "machines", "grbl-bender.json")).read())
    (machines / "nan-bender.json").write_text(json.dumps(dict(base, max_bend_deg=float("nan"))))
    (machines / "limp.json").write_text(json.dumps(dict(base, springback="none")))
    (machines / "broken.json").write_text("{ not json")
    monkeypatch.setenv("WIREWB_PROFILES", str(tmp_path))
    with pytest.raises(WireWBError, match="'max_bend_deg' must be a non-negative number"):
        load_machine("nan-bender")
    with pytest.raises(WireWBError, match="springback must be an object"):
        load_machine("limp")
    with pytest.raises(WireWBError, match="cannot read machine profile"):
        load_machine("broken")
    with pytest.raises(WireWBError, match="unknown machine profile 'nowhere'"):
        load_machine("nowhere")


def test_friction_must_be_a_number():
    with pytest.raises(WireWBError, match="friction coefficient must be a non-negative number"):
        friction_widening(float("nan"))


def test_machine_limits_are_checked_when_the_profile_loads(tmp_path, monkeypatch):
    machines = tmp_path / "machines"
    machines.mkdir()
    base = json.loads(open(os.path.join(BUILTIN, "machines", "grbl-bender.json")).read())
    (machines / "no-strike.json").write_text(json.dumps(dict(base, strike_increment_mm=0)))
    (machines / "over-bend.json").write_text(json.dumps(dict(base, max_bend_deg=200)))
    monkeypatch.setenv("WIREWB_PROFILES", str(tmp_path))
    with pytest.raises(WireWBError, match="strike_increment_mm must be positive"):
        load_machine("no-strike")
    with pytest.raises(WireWBError, match=r"max_bend_deg must be in \(0, 180\]"):
        load_machine("over-bend")


def test_every_export_path_picks_the_programs_own_machine_first():
    from WireWorkbench.fabrication.exporters import default_machine
    program = from_json(dict(GOOD, machine="tuneit-desktop"))   # a grbl machine of its own
    assert default_machine("grbl", program).name == "tuneit-desktop"
    assert default_machine("htm", program).name == "htm-3d-bender"
    assert default_machine("lra", program).name == "tuneit-desktop"   # any machine suits LRA
    assert default_machine("lra", from_json(dict(GOOD, machine=""))).name == "tuneit-desktop"   # the fallback


def test_an_open_svg_path_that_ends_near_its_start_stays_open(tmp_path):
    from WireWorkbench.geometry.wire_io import read_wires
    svg = tmp_path / "nearly.svg"
    svg.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="2000mm" height="100mm" '
                   'viewBox="0 0 2000 100"><path d="M 1000 10 L 1050 10 L 1050 60 L 1000.000005 10" '
                   'fill="none" stroke="black"/></svg>')
    (wire,) = read_wires(str(svg))
    assert not wire.closed


def test_a_failed_write_leaves_no_temporary_file(tmp_path):
    from WireWorkbench.fileio import write_atomically
    with pytest.raises(TypeError):
        write_atomically(str(tmp_path / "x.json"), 5)   # neither text nor bytes: fails mid-write
    assert list(tmp_path.iterdir()) == []


def test_write_all_makes_the_folders_it_needs_and_leaves_none_when_it_fails(tmp_path):
    from WireWorkbench.fileio import write_all
    (tmp_path / "report.json").write_text("an earlier run's")

    def full_disk(path):
        raise WireWBError("cannot write %s: no space left on device" % path)

    for failing in (full_disk, 5):   # a writer that fails, content neither text nor bytes
        with pytest.raises((WireWBError, TypeError)):
            write_all({str(tmp_path / "report.json"): "new", str(tmp_path / "wires" / "1.svg"): "<svg/>",
                       str(tmp_path / "out" / "programs" / "1.json"): failing}, make_folders=True)
        assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]
        assert (tmp_path / "report.json").read_text() == "an earlier run's"
    write_all({str(tmp_path / "out" / "programs" / "1.json"): "{}", str(tmp_path / "report.json"): "new"},
              make_folders=True)
    assert (tmp_path / "out" / "programs" / "1.json").read_text() == "{}"
    with pytest.raises(WireWBError, match="does not exist"):   # without make_folders: refused, as before
        write_all({str(tmp_path / "elsewhere" / "x.json"): "{}"})


def test_a_matrix_without_columns_reports_its_rank():
    import numpy as np
    from WireWorkbench.planar.stability import stable_by_basis
    answer = stable_by_basis(np.zeros((12, 0)), 2)
    assert not answer.stable and answer.failed_load is None and answer.rank == 0
