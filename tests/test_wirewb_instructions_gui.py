"""'Make instructions' in the real FreeCAD GUI under Xvfb: TechDraw pages and the PDF."""
import json
import os

import pytest

from conftest import ROOT
from gui_runner import gui_available, run_gui_macro

pytestmark = pytest.mark.skipif(not gui_available(), reason="needs freecad and xvfb-run")


def test_make_instructions_command(tmp_path):
    from WireWorkbench.cli import main
    from test_wirewb_gui import assert_not_blank
    planar = tmp_path / "planar"
    assert main(["planar", os.path.join(ROOT, "examples", "blob.obj"), "--plane", "z=40", "--plane", "x=0",
                 "--plane", "y=0", "--plane", "origin=25,0,40 normal=1,0,0.4", "--spacing", "4",
                 "--machine", "none", "--out", str(planar)]) == 0   # the layering: its wires do not hold
    code, log = run_gui_macro("instructions_macro.py", str(tmp_path),
                              {"WIREWB_GUI_DESIGN": str(planar / "design.FCStd")})
    assert code == 0
    assert "Traceback" not in log, log
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["ok"] and result["accepted"]
    recorded = "\n".join(result["recorded"])     # both panels' work, as lines a macro replays
    assert "make_instructions(App.getDocument(" in recorded and "make_human_bending(" in recorded, recorded
    assert "pdf=" in recorded
    assert result["default_pdf"] == str(planar / "design-assembly.pdf")
    pages = result["pages"]
    assert pages[0].endswith("cover") and [p.split(": ")[1] for p in pages[1:5]] == [
        "step 1", "step 2", "step 3", "step 4"]
    assert all(views == ["TechDraw::DrawViewSymbol"] for views in result["views"])
    assert result["broken"] == [] and result["undo"] == ["Make instructions"]
    assert result["editable"] == {"Title": "WireWorkbench instructions"}
    assert result["active_view"].startswith("Assembly instructions 4: step 3")
    assert (tmp_path / "gui-assembly.pdf").stat().st_size > 10000
    assert_not_blank(tmp_path / "techdraw.png", least=0.02)
    # TechDraw's own export of the page: the template's editable title, and the sheet drawn
    # (Qt writes the symbol's texts as glyph outlines, so the content shows as many paths)
    svg = (tmp_path / "techdraw-step.svg").read_text()
    assert 'freecad:editable="Title"' in svg and svg.count("<path") > 20 and len(svg) > 100000
    # a selected wire with a tuned point: its human-bending sheet, summary and one point page
    assert result["human_bending_accepted"]
    assert [p.split(": ", 1)[1] for p in result["human_bending_pages"]] == ["human bending", "tuned point 1"]
    assert (tmp_path / "gui-human-bending.pdf").stat().st_size > 5000
    assert_not_blank(tmp_path / "techdraw-human-bending.png", least=0.02)
