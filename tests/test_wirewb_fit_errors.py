"""Bad input to the fitting and to `wirewb fit`: one clear WireWBError, exit 2, files untouched."""
import json
import os
import subprocess

import numpy as np
import pytest

from WireWorkbench.errors import WireWBError
from WireWorkbench.geometry.wire_io import read_obj, read_svg, read_wires
from WireWorkbench.tuneit.fitting import fit_wire

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def wirewb(*args):
    proc = subprocess.run([os.path.join(ROOT, "wirewb")] + [str(a) for a in args],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=120)
    return proc.returncode, proc.stdout.decode(), proc.stderr.decode()


SQUARE = [[0, 0], [50, 0], [50, 50], [0, 50]]


@pytest.mark.parametrize("points, closed, message", [
    ([[0, 0], [10, 0], [10, 0], [20, 5]], False, r"points 1 and 2 repeat the same position"),
    ([[0, 0], [30, 0], [0, 0.0]], False, r"doubles back on itself at point 1"),
    ([[0, 0], [20, 0], [40, 0], [60, 0]], True, r"all its points on one straight line"),
    ([[0, 0]], False, r"needs at least 2 points"),
    ([[0, 0, 0, 0], [1, 1, 1, 1]], False, r"\(x, y\) or \(x, y, z\)"),
    ([[0, 0], [np.nan, 1]], False, r"NaN"),
])
def test_bad_wires_are_refused_with_a_reason(points, closed, message):
    with pytest.raises(WireWBError, match=message):
        fit_wire(points, closed, "tuneit-desktop", 0.6)


def test_collinear_points_of_an_open_wire_are_one_straight_feed():
    result = fit_wire([[0, 0], [20, 0], [40, 0], [60, 0]], False, "tuneit-desktop", 0.6)
    assert [s.to_json() for s in result.program.steps] == [{"op": "feed", "length": 60.0},
                                                          {"op": "cut"}]


def test_a_corner_sharper_than_alpha_max_is_located():
    # a 150 degree turn 40 mm along: no bend of the Tune-It machine makes it
    points = [[0, 0], [40, 0], [40 - 40 * np.cos(np.radians(30)), 40 * np.sin(np.radians(30))]]
    with pytest.raises(WireWBError, match=r"turns 150\.0 deg at point 1 \(40, 0, 0\), 40\.0 of 80\.0 mm "
                                          r"along it, more than alpha_max 110 deg .*split the wire there"):
        fit_wire(points, False, "tuneit-desktop", 0.6)


def test_a_tolerance_no_chain_meets_is_located():
    # a zigzag of 3 mm teeth 2 mm high after a 50 mm run: lines of L_min 7 mm cannot follow it
    teeth = [[50 + 3 * k, 2 * (k % 2)] for k in range(1, 12)]
    points = [[0, 0], [50, 0]] + teeth
    with pytest.raises(WireWBError, match=r"within epsilon 0\.1 mm of the wire past 50\.0 of"):
        fit_wire(points, False, "tuneit-desktop", 0.1)


@pytest.mark.parametrize("kwargs, message", [
    ({"method": "graphcut"}, "unknown fitting method 'graphcut'"),
    ({"eps": 0.0}, "epsilon must be a positive number"),
    ({"machine": "no-such-bender"}, "unknown machine profile 'no-such-bender'"),
])
def test_bad_options_are_refused(kwargs, message):
    options = {"machine": "tuneit-desktop", "eps": 0.6, "method": "dp"}
    options.update(kwargs)
    with pytest.raises(WireWBError, match=message):
        fit_wire(SQUARE, True, **options)


def test_svg_without_a_path(tmp_path):
    empty = tmp_path / "empty.svg"
    empty.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="10mm" height="10mm">'
                     '<text x="1" y="5">no wire here</text></svg>')
    with pytest.raises(WireWBError, match="has no path or shape to bend"):
        read_svg(str(empty))


def test_broken_files(tmp_path):
    csv_file = tmp_path / "wire.csv"
    csv_file.write_text("x,y\n0,0\n10,zero\n")
    with pytest.raises(WireWBError, match="line 3: expected numbers"):
        read_wires(str(csv_file))
    json_file = tmp_path / "wire.json"
    json_file.write_text('{"points": [[0, 0], [1]]}')
    with pytest.raises(WireWBError, match="every point must be"):
        read_wires(str(json_file))
    with pytest.raises(WireWBError, match="cannot read wires from .*use SVG, CSV"):
        (tmp_path / "wire.dxf").write_text("0\nEOF\n")
        read_wires(str(tmp_path / "wire.dxf"))


def test_branched_obj_is_refused(tmp_path):
    branched = tmp_path / "y.obj"
    branched.write_text("v 0 0 0\nv 10 0 0\nv 20 5 0\nv 20 -5 0\nl 1 2 3\nl 2 4\n")
    with pytest.raises(WireWBError, match=r"branched at vertex 2 \(3 edges meet there\)"):
        read_obj(str(branched))


def test_cli_errors_exit_2_and_leave_the_output_alone(tmp_path):
    out = tmp_path / "fitted.json"
    out.write_text("previous result")
    bad = tmp_path / "cusp.csv"
    bad.write_text("0,0\n30,0\n5,0\n")
    code, _, stderr = wirewb("fit", bad, "--no-split", "--out", out)
    assert code == 2
    assert stderr.startswith("wirewb fit: error: the wire doubles back on itself at point 1")
    assert "Traceback" not in stderr
    assert out.read_text() == "previous result"
    code, _, stderr = wirewb("fit", tmp_path / "missing.svg", "--out", out)
    assert code == 2 and "no such file" in stderr
    good = tmp_path / "square.json"
    good.write_text(json.dumps({"points": SQUARE, "closed": True}))
    code, _, stderr = wirewb("fit", good, "--wire", "3", "--out", out)
    assert code == 2 and "--wire 3 does not exist" in stderr
    assert out.read_text() == "previous result"
