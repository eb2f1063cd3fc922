"""Refused wires in the real FreeCAD GUI under Xvfb: the rest shapes that run into themselves
(sphere.ply contours 1 and 4 cut where the user put the cut, written by `wirewb planar`) are drawn thick and red, the others
thin and grey, in the design as the CLI wrote it, after the refusal is cleared, and reopened."""
import json

import pytest

from gui_runner import gui_available, run_gui_macro
from test_wirewb_gui import assert_not_blank, read_png
from test_wirewb_planar_wires_cli import REFUSING_CUTS, sphere_arguments

pytestmark = pytest.mark.skipif(not gui_available(), reason="needs freecad and xvfb-run")

RED, GREY = [0.9, 0.05, 0.05], [0.45, 0.45, 0.45]


def test_refused_wires_are_red_in_the_3d_view(tmp_path):
    from WireWorkbench.cad.freecad_env import import_freecad
    from WireWorkbench.cli import main
    import_freecad()
    out = tmp_path / "sphere"
    assert main(sphere_arguments(out) + ["--machine", "diwire", "--torque-fraction", "0.6"] + REFUSING_CUTS) == 0
    report = json.loads((out / "report.json").read_text())
    refused = sorted(str(w["id"]) for w in report["wires"] if w["refused"])
    assert refused == ["1", "4"]
    code, log = run_gui_macro("refused_macro.py", str(tmp_path), {"WIREWB_GUI_DESIGN": str(out / "design.FCStd")})
    assert code == 0 and "Traceback" not in log, log
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["ok"], log
    for cid, (is_refused, colour, width, visible) in result["opened"].items():
        assert is_refused == (cid in refused) and visible
        assert (colour, width) == ((RED, 4.0) if is_refused else (GREY, 2.0)), cid
    cleared = result["cleared"]
    assert [cid for cid, look in cleared.items() if look[0]] == refused[1:]
    assert cleared[refused[0]][1:3] == [GREY, 2.0] and cleared[refused[1]][1:3] == [RED, 4.0]
    assert result["reopened"] == result["opened"]            # the look is saved with the design
    assert_not_blank(tmp_path / "refused_design.png")
    picture = read_png(tmp_path / "refused_rest_shapes.png")[..., :3]   # the refused wires drawn red
    red = (picture[..., 0] > 0.8) & (picture[..., 1] < 0.25) & (picture[..., 2] < 0.25)
    grey = (abs(picture - 0.45) < 0.08).all(axis=-1)
    assert red.sum() > 500 and grey.sum() > 500
