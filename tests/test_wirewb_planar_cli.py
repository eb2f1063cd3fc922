"""wirewb planar: the report contract, its errors, the demo stage and the real meshes."""
import json
import os

import numpy as np
import pytest

from conftest import shared_path
from WireWorkbench.cli import main
from WireWorkbench.cli.planar_cmd import demo_stage, parse_contour_ids
from WireWorkbench.errors import WireWBError
from WireWorkbench.geometry.structure import Plane
from WireWorkbench.planar.contact import CONFIGURATIONS
from WireWorkbench.planar.generate import TABLE2_SIZES, ellipsoid_structure, general_planes, table2_structure
from WireWorkbench.planar.report import layer_and_report
from WireWorkbench.profiles import load_material

STEEL = load_material("steel-3mm")


def planar_report(structure, material, contour_ids=None):
    return layer_and_report(structure, material, contour_ids)[1]
CONTRACT = {"stable", "assembly_order", "crossings", "search", "timings"}
CROSSING_KEYS = {"contours", "point", "top", "configuration", "modification"}


def three_rings():
    return ellipsoid_structure((100.0, 100.0, 100.0),
                               [Plane((0, 0, 0), n) for n in ((0, 0, 1), (1, 0, 0), (0, 1, 0))], 64)


def check_contract(report):
    assert CONTRACT <= set(report)
    assert {"nodes", "lps"} <= set(report["search"]) and "layering" in report["timings"]
    for crossing in report["crossings"]:
        assert CROSSING_KEYS <= set(crossing)
        assert crossing["configuration"] in CONFIGURATIONS
        assert crossing["top"] is None or crossing["top"] in crossing["contours"]
        assert len(crossing["point"]) == 3
    json.dumps(report)                      # plain JSON all the way down


def test_report_of_a_generated_structure_keeps_the_contract():
    report = planar_report(table2_structure(*TABLE2_SIZES["Duck"]), STEEL)
    check_contract(report)
    assert report["stable"] and sorted(report["assembly_order"]) == [1, 2, 3, 4, 5]
    assert report["verification"]["all_stable"]
    assert [len(s["contours"]) for s in report["verification"]["steps"]] == [2, 3, 4, 5]
    assert report["verification"]["steps"][0]["forces_only"]
    assert report["material"] == {"name": "steel-3mm", "friction": 0.32}
    assert report["gravity"]["stable"] and report["gravity"]["weight_N"] > 0


def test_contour_selection_and_its_errors():
    structure = three_rings()
    report = planar_report(structure, STEEL, contour_ids=[1, 2])
    assert sorted(report["assembly_order"]) == [1, 2] and len(report["crossings"]) == 2
    assert parse_contour_ids("3, 1,2") == [3, 1, 2]
    with pytest.raises(WireWBError, match="no contour 7; the structure has contours 1, 2, 3"):
        structure.subset([1, 7])
    with pytest.raises(WireWBError, match="separated by commas"):
        parse_contour_ids("1;2")
    with pytest.raises(WireWBError, match="names no contour"):
        parse_contour_ids(",")


def test_an_unstable_structure_reports_what_blocks_it():
    cap = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    planes = [Plane((0, 0, 0), n) for n in ((0, 0, 1), (1, 0, 0), (0, 1, 0))] + [Plane(cap * 94.0, cap)]
    report = planar_report(ellipsoid_structure((100.0, 100.0, 100.0), planes, 64), STEEL)
    check_contract(report)
    assert not report["stable"] and report["assembly_order"] == []
    assert sorted(report["partial_order"]) == [1, 2, 3] and report["blocking_wires"] == [4]
    assert all(4 in c["contours"] for c in report["blocking_crossings"])
    assert any("contour 4 cannot be held" in line for line in report["advice"])
    # the partial order is what gets re-checked, and it stands
    assert report["verification"]["order"] == "partial_order" and report["verification"]["all_stable"]
    assert report["warnings"] == []


def test_a_shape_small_beside_the_wire_is_flagged():
    tiny = ellipsoid_structure((10.0, 10.0, 10.0),
                               [Plane((0, 0, 0), n) for n in ((0, 0, 1), (1, 0, 0), (0, 1, 0))], 64)
    report = planar_report(tiny, STEEL)
    assert any("scale the shape up (at least 90 mm)" in w for w in report["warnings"])


def test_demo_stage_layers_the_built_in_example(tmp_path, freecad):
    results = {}
    demo_stage(str(tmp_path), results)
    report = json.loads((tmp_path / "planar" / "report.json").read_text())
    check_contract(report)
    assert report["layering_stable"] and results["planar"]["stable"]
    # its wires, made for the 15 mm feeds of the diwire profile, do not hold at 100 mm: said why
    assert not report["stable"] and report["holds"]["reasons"] and len(report["wires"]) == 4
    assert report["verification"]["all_stable"]
    assert sorted(report["assembly_order"]) == [1, 2, 3, 4] and len(report["crossings"]) == 10
    for name in ("structure.json", "design.FCStd"):
        assert (tmp_path / "planar" / name).exists()


def test_cli_errors_exit_2_and_write_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["planar", "shape.obj", "--out", str(out)]) == 2
    assert "give at least one --plane" in capsys.readouterr().err
    assert main(["planar", "shape.obj", "--plane", "z=0", "--material", "gold", "--out", str(out)]) == 2
    assert "unknown material profile 'gold'" in capsys.readouterr().err
    assert main(["planar", "shape.obj", "--plane", "z=0", "--contours", "x", "--out", str(out)]) == 2
    assert "--contours takes contour ids" in capsys.readouterr().err
    assert main(["planar", "shape.obj", "--plane", "z=0", "--out", str(tmp_path / "no" / "out")]) == 2
    assert "parent folder of --out does not exist" in capsys.readouterr().err
    assert not out.exists()


# -- real meshes (the lead's slicing, FreeCAD's OCC) -------------------------------------

MESHES = ["teddy.obj", "duck.obj", "spot.obj", "bunny_8k.obj", "blub_fish.obj", "bob.obj", "sphere.ply"]
def plane_text(plane):
    return "origin=%s normal=%s" % (",".join("%.6f" % v for v in plane.origin),
                                    ",".join("%.6f" % v for v in plane.normal))


def planar_arguments(name, count):
    from WireWorkbench.cad.shapes import load_shape_file
    path = shared_path("meshes", name)
    _, (points, _) = load_shape_file(path)
    size = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
    arguments = ["planar", path, "--spacing", "%g" % (size / 100), "--window", "%g" % (size / 30),
                 "--machine", "none"]     # the layering alone: most meshes are a few mm across
    for plane in general_planes(points.min(axis=0), points.max(axis=0), count):
        arguments += ["--plane", plane_text(plane)]
    return arguments


# four planes leave bunny and bob without three wires that stand (see the test below): five there
CASES = [(name, count) for name in MESHES for count in (4, 8)
         if (name, count) not in (("bunny_8k.obj", 4), ("bob.obj", 4))] + [("bunny_8k.obj", 5), ("bob.obj", 5)]


@pytest.mark.parametrize("name, count", CASES)
def test_real_meshes_give_a_stable_order_checked_step_by_step(freecad, tmp_path, name, count):
    pytest.importorskip("WireWorkbench.cad.slicing")
    arguments = planar_arguments(name, count)
    out = tmp_path / "first"
    code = main(arguments + ["--out", str(out)])
    report = json.loads((out / "report.json").read_text())
    check_contract(report)
    assert code == (0 if report["stable"] else 1)    # scripts can tell
    if not report["stable"]:
        # what the advice says: keep the contours that can stand (islands such as ears drop out)
        assert report["blocking_wires"] and len(report["partial_order"]) >= 3
        chosen = ",".join(map(str, sorted(report["partial_order"])))
        out = tmp_path / "kept"
        assert main(arguments + ["--contours", chosen, "--out", str(out)]) == 0
        report = json.loads((out / "report.json").read_text())
    assert report["stable"] and len(report["assembly_order"]) >= 4
    assert report["verification"]["all_stable"]           # the paper's test on every step
    assert report["timings"]["layering"] < 5.0
    assert os.path.exists(out / report["structure_json"])
    assert report["design"] == "design.FCStd" and os.path.exists(out / "design.FCStd")


def test_design_document_holds_the_layering(freecad, tmp_path):
    pytest.importorskip("WireWorkbench.cad.slicing")
    out = tmp_path / "sphere"
    assert main(planar_arguments("sphere.ply", 4) + ["--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    doc = freecad.openDocument(str(out / "design.FCStd"))
    try:
        assembly = [o for o in doc.Objects if o.Name.startswith("Assembly") and hasattr(o, "Order")][0]
        assert assembly.Stable == report["stable"] is True
        assert assembly.Order == ["Contour %d" % i for i in report["assembly_order"]]
        crossings = [o for o in doc.Objects if hasattr(o, "Configuration")]
        assert sorted(o.Configuration for o in crossings) == \
            sorted(c["configuration"] for c in report["crossings"])
        assert sum(o.Active for o in crossings) == sum(c["active"] for c in report["crossings"])
    finally:
        freecad.closeDocument(doc.Name)


def test_a_real_mesh_that_cannot_stand_says_why(freecad, tmp_path, capsys):
    # four planes through the bunny: seven contours, none held at three crossings off one line
    pytest.importorskip("WireWorkbench.cad.slicing")
    out = tmp_path / "bunny"
    assert main(planar_arguments("bunny_8k.obj", 4) + ["--out", str(out)]) == 1
    report = json.loads((out / "report.json").read_text())
    assert not report["stable"] and report["assembly_order"] == [] and report["partial_order"] == []
    assert len(report["blocking_wires"]) == 7
    assert sum("cannot be held" in line for line in report["advice"]) == 5
    assert "NOT stable" in capsys.readouterr().out


def test_the_papers_torus_stands_whole_but_cannot_be_assembled_one_wire_at_a_time(freecad):
    # Miguel 2016, section 6: a torus cut by planes across its axis (one through the middle,
    # two near the top and bottom) and by radial planes has a stable final configuration,
    # but every stable intermediate needs more than three wires.
    pytest.importorskip("WireWorkbench.cad.slicing")
    from WireWorkbench.cad.shapes import load_shape_file
    from WireWorkbench.cad.slicing import slice_shape_file
    from WireWorkbench.planar import contact, layering
    from WireWorkbench.planar.stability import stable_by_single_lp
    path = shared_path("meshes", "torus.stl")
    _, (points, _) = load_shape_file(path)
    low, high = points.min(axis=0), points.max(axis=0)
    centre, size = (low + high) / 2, float(np.linalg.norm(high - low))
    half_tube = (high - low)[2] / 2
    planes = [Plane(centre + (0, 0, dz), (0, 0, 1)) for dz in (0.0, 0.95 * half_tube, -0.95 * half_tube)]
    planes += [Plane(centre + (0, 4e-4, 0), (np.cos(a), np.sin(a), 0)) for a in np.radians([0, 60, 120])]
    structure = slice_shape_file(path, planes, spacing=size / 150).structure
    assert (len(structure.contours), len(structure.crossings)) == (12, 36)
    pairs = [tuple(c.contours) for c in structure.crossings]
    assert len(set(pairs)) == len(pairs)           # no two wires cross twice: no pair can stand
    result = layering.solve_layering(structure, STEEL.friction, size / 40)
    assert not result.stable and result.partial_order == []
    assert "no two contours form a stable pair: a pair needs two crossings" in result.advice
    assert any("several wires inserted at once" in line for line in result.advice)
    # ... yet the whole torus stands in some layering.  Barely: M is 1e-5 from a free motion,
    # where the paper's basis LPs overflow HiGHS (see stability.py), so the single LP answers.
    model = contact.contact_model(structure, STEEL.friction, size / 40)
    rng = np.random.default_rng(6)
    answers = [stable_by_single_lp(model.matrix(rng.choice([-1, 1], size=36)), 12) for _ in range(40)]
    standing = [a for a in answers if a.stable]
    assert len(standing) >= 4 and all(a.rank == 66 for a in standing)
    assert all(0 < a.conditioning < 1e-4 for a in standing)
