"""A saved design reopened in a fresh FreeCAD process that found WireWorkbench only on sys.path
(no installed Mod): FreeCAD restores a proxy only from a module already imported or lying in a
Mod folder, so importing WireWorkbench.features first is what keeps the features parametric."""
import json
import os
import shutil
import subprocess
import textwrap

import pytest

from conftest import ROOT
from WireWorkbench.geometry.planes import parse_plane

pytestmark = pytest.mark.skipif(shutil.which("freecadcmd") is None, reason="needs freecadcmd")

PLANES = ["z=40", "x=0", "y=0"]

REOPEN = textwrap.dedent("""
    import json, sys
    sys.path.append(%(root)r)
    import FreeCAD
    if %(register)r:
        import WireWorkbench.features   # registers every proxy module before the document opens
    doc = FreeCAD.openDocument(%(path)r)
    proxies = {o.Name: type(o.Proxy).__name__ for o in doc.Objects if hasattr(o, "Proxy")}
    plane, contour = doc.getObject("SlicePlane001"), doc.getObject("Contour001")
    before = (plane.Shape.BoundBox.XLength, [tuple(v) for v in contour.Points])
    plane.Size = 33
    plane.Placement = FreeCAD.Placement(FreeCAD.Vector(12, 0, 40), plane.Placement.Rotation)
    doc.recompute()
    after = (plane.Shape.BoundBox.YLength, [tuple(v) for v in contour.Points])
    print("RESULT=" + json.dumps({"proxies": proxies, "size": [before[0], after[0]],
                                  "contour_moved": before[1] != after[1],
                                  "contour_x": sorted({round(p[0], 6) for p in after[1]})}))
""")


def reopen_in_fresh_process(tmp_path, path, register):
    script = tmp_path / ("reopen_%s.py" % register)
    script.write_text(REOPEN % {"root": ROOT, "path": str(path), "register": register})
    home = tmp_path / "home"          # no Mod folder holds WireWorkbench in this HOME
    home.mkdir(exist_ok=True)
    proc = subprocess.run(["freecadcmd", str(script)], env=dict(os.environ, HOME=str(home)),
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=300)
    log = proc.stdout.decode("utf-8", "replace")
    lines = [line for line in log.splitlines() if "RESULT=" in line]
    assert proc.returncode == 0 and lines, log
    return json.loads(lines[-1].split("RESULT=", 1)[1]), log


@pytest.fixture
def saved_design(freecad, tmp_path):
    from WireWorkbench.features.design import write_design
    path = tmp_path / "design.FCStd"
    write_design(os.path.join(ROOT, "examples", "blob.obj"), [parse_plane(p) for p in PLANES], str(path))
    return path


def test_features_restore_and_recompute_once_the_package_is_imported(saved_design, tmp_path):
    result, log = reopen_in_fresh_process(tmp_path, saved_design, register=True)
    assert "blocked import" not in log
    assert {name.rstrip("0123456789") for name, kind in result["proxies"].items() if kind != "NoneType"} == \
        {"SlicePlane", "Sections", "Contour", "Structure", "Crossing"}
    assert result["proxies"]["SlicePlane001"] == "SlicePlane"
    first, second = result["size"]
    assert second == pytest.approx(33.0) and first != pytest.approx(33.0)   # the plane recomputed
    assert result["contour_moved"] and result["contour_x"] == [12.0]      # so did its contour


def test_without_the_import_freecad_blocks_the_proxies(saved_design, tmp_path):
    # what FreeCAD does to a package found only on sys.path: the reason for the import above
    result, log = reopen_in_fresh_process(tmp_path, saved_design, register=False)
    assert "blocked import of module 'WireWorkbench.features" in log
    lost = [name for name, kind in result["proxies"].items() if kind == "NoneType" and name != "Shape"]
    assert "SlicePlane" in lost
    if len(lost) < len(result["proxies"]) - 1:
        # FreeCAD 0.20.2 imports the package while it checks the first module, so the other
        # objects restore: they name the ones that lost their code
        assert "opened without the code of SlicePlane (FreeCAD blocked" in log
