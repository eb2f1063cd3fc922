"""wirewb calibrate (Miguel 2016, 5.1 and 5.2): known answers from generated measurements."""
import json

import numpy as np
import pytest
from scipy.optimize import least_squares

from WireWorkbench.cli import main
from WireWorkbench.fabrication import calibration
from WireWorkbench.fabrication.single_bend import compensate
from WireWorkbench.planar import rest_shape
from WireWorkbench.profiles import load_machine, load_material


@pytest.fixture
def profiles(tmp_path, monkeypatch):
    folder = tmp_path / "profiles"
    monkeypatch.setenv("WIREWB_PROFILES", str(folder))
    return folder


def cantilever(stiffness, load_g, nodes=16, length_m=0.3):
    """Centre line (mm) of a straight wire clamped horizontally, load_g hung at its tip:
    the direct problem of eqs (9)-(11) solved here."""
    lengths = np.full(nodes - 1, length_m / (nodes - 1))
    force = {nodes - 1: np.array([0.0, -load_g * 1e-3 * 9.81])}
    zero = np.zeros(nodes - 2)
    solution = least_squares(rest_shape.equilibrium_residual, zero, method="lm",
                             args=(zero, lengths, np.zeros(2), 0.0, force, stiffness), xtol=1e-15, ftol=1e-15)
    return rest_shape.chain(np.zeros(2), 0.0, lengths, solution.x) * 1e3


def write_csv(path, header, rows):
    path.write_text(",".join(header) + "\n" + "\n".join(",".join("%.9g" % v for v in row) for row in rows) + "\n")
    return str(path)


def test_stiffness_and_plastic_limit_from_a_load_series(tmp_path, profiles, capsys):
    rows = []
    for frame, load in enumerate(range(100, 1100, 100)):
        permanent = 0.0 if load <= 700 else 2.0        # past 700 g the wire stays bent
        for x, y in cantilever(0.73, load):
            rows.append((frame, load, x, y, permanent))
    path = write_csv(tmp_path / "loads.csv", ("frame", "load_g", "x_mm", "y_mm", "permanent_set_mm"), rows)
    assert main(["calibrate", "stiffness", path, "--material", "steel-3mm"]) == 0
    written = load_material("steel-3mm-calibrated")
    assert written.bending_stiffness_Nm2 == pytest.approx(0.73, rel=1e-6)
    tip_x = cantilever(0.73, 700)[-1, 0] * 1e-3
    assert written.max_torque_Nm == pytest.approx(0.7 * 9.81 * tip_x, rel=1e-7)
    assert "7 of 10 frames elastic" in capsys.readouterr().out
    assert written.friction == load_material("steel-3mm").friction    # the rest copied


def test_springback_line_inverted_into_the_machine_profile(tmp_path, profiles):
    commanded = np.arange(10, 130, 10.0)
    measured = (commanded - 3.0) / 1.08                   # the wire keeps less than commanded
    path = write_csv(tmp_path / "bends.csv", ("commanded_deg", "measured_deg"), zip(commanded, measured))
    assert main(["calibrate", "springback", path, "--machine", "diwire", "--material", "steel-3mm"]) == 0
    machine = load_machine("diwire-steel-3mm")
    assert machine.springback["scale"] == pytest.approx(1.08) and machine.springback["offset_deg"] == pytest.approx(3.0)
    assert compensate(45.0, machine) == pytest.approx(45.0 * 1.08 + 3.0)
    assert machine.min_feed_mm == 15.0
    assert json.loads((profiles / "machines" / "diwire-steel-3mm.json").read_text())["name"] == "diwire-steel-3mm"


def test_friction_is_the_tangent_of_the_tilt(tmp_path, profiles):
    path = write_csv(tmp_path / "tilt.csv", ("angle_deg",), [(17.0,), (18.0,), (19.0,)])
    assert main(["calibrate", "friction", path, "--material", "brass-3mm", "--name", "my-brass"]) == 0
    assert load_material("my-brass").friction == pytest.approx(np.tan(np.radians(18.0)))


def test_bad_measurements_say_what_is_wrong(tmp_path, profiles, capsys):
    missing = write_csv(tmp_path / "a.csv", ("commanded",), [(1,)])
    assert main(["calibrate", "springback", missing, "--machine", "diwire", "--material", "steel-3mm"]) == 2
    assert "lacks the column(s) commanded_deg" in capsys.readouterr().err
    text = tmp_path / "b.csv"
    text.write_text("angle_deg\nsteep\n")
    assert main(["calibrate", "friction", str(text), "--material", "steel-3mm"]) == 2
    assert "line 2: angle_deg must be a number" in capsys.readouterr().err
    over = write_csv(tmp_path / "c.csv", ("commanded_deg", "measured_deg"), [(10, 13), (20, 23)])
    assert main(["calibrate", "springback", over, "--machine", "diwire", "--material", "steel-3mm"]) == 2
    assert "bends further than commanded" in capsys.readouterr().err
    assert main(["calibrate", "friction", str(tmp_path / "none.csv"), "--material", "steel-3mm"]) == 2
    assert not (profiles / "materials").exists()
    with pytest.raises(Exception):
        calibration.fit_friction([95.0])
