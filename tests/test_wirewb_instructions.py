"""Printable instructions read back from the PDF: pages, texts (pdftotext), true lengths in
the PDF's own coordinates (pypdf), nothing outside the margins; the CLI contract and errors."""
import json
import math
import os
import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from WireWorkbench.cli import main
from WireWorkbench.cli.instructions_cmd import assembly_pdf, human_bending_pdf
from WireWorkbench.planar.report import layer_and_report
from WireWorkbench.errors import WireWBError
from WireWorkbench.fabrication.bend_program import BendProgram, Step, from_json
from WireWorkbench.fileio import write_json
from WireWorkbench.geometry.structure import Plane
from WireWorkbench.instructions import views
from WireWorkbench.instructions.booklet import BookletData, Part, assembly_pages, booklet_data
from WireWorkbench.instructions.page import MARGIN_MM, clip_polyline
from WireWorkbench.instructions.render_pdf import write_pdf
from WireWorkbench.planar.generate import ellipsoid_structure
from WireWorkbench.profiles import load_material

pypdf = pytest.importorskip("pypdf", reason="python3-pypdf (tools/setup-debian.sh) reads the PDFs back")
PT = 25.4 / 72.0
needs_poppler = pytest.mark.skipif(shutil.which("pdftotext") is None, reason="needs poppler-utils")


# ---------------------------------------------------------------- reading a PDF back

def page_texts(path):
    """pdftotext's text of every page (form feed separates them)."""
    out = subprocess.run(["pdftotext", "-layout", str(path), "-"], check=True,
                         stdout=subprocess.PIPE).stdout.decode("utf-8")
    return out.split("\f")[:-1]


def stroked_paths(path, page_number):
    """Every stroked path of a page as (n, 2) arrays in mm, from the content stream operators."""
    reader = pypdf.PdfReader(str(path))
    page = reader.pages[page_number]
    operations = pypdf.generic.ContentStream(page.get_contents(), reader).operations
    paths, current, stack, ctm = [], [], [], np.eye(3)

    def point(x, y):
        return (np.array([float(x), float(y), 1.0]) @ ctm)[:2] * PT
    for operands, op in operations:
        if op == b"q":
            stack.append(ctm.copy())
        elif op == b"Q":
            ctm = stack.pop()
        elif op == b"cm":
            a, b, c, d, e, f = map(float, operands)
            ctm = np.array([[a, b, 0], [c, d, 0], [e, f, 1]]) @ ctm
        elif op == b"m":
            current.append([point(*operands)])
        elif op == b"l":
            current[-1].append(point(*operands))
        elif op == b"c":
            current[-1].append(point(*operands[4:6]))
        elif op in (b"S", b"s", b"B", b"b"):
            paths += [np.array(p) for p in current if len(p) > 1]
            current = []
        elif op in (b"f", b"F", b"n", b"f*"):
            current = []
    return paths


def page_size_mm(path, page_number=0):
    box = pypdf.PdfReader(str(path)).pages[page_number].mediabox
    return float(box.width) * PT, float(box.height) * PT


def segments_mm(paths):
    return np.concatenate([np.linalg.norm(np.diff(p, axis=0), axis=1) for p in paths])


def word_boxes(path):
    """(page, xmin, ymin, xmax, ymax) in mm of every word pdftotext finds (y down)."""
    import xml.etree.ElementTree as ET
    out = subprocess.run(["pdftotext", "-bbox", str(path), "-"], check=True, stdout=subprocess.PIPE).stdout
    root = ET.fromstring(out)
    boxes = []
    for number, page in enumerate(root.iter("{http://www.w3.org/1999/xhtml}page")):
        for word in page.iter("{http://www.w3.org/1999/xhtml}word"):
            boxes.append((number, *(float(word.get(k)) * PT for k in ("xMin", "yMin", "xMax", "yMax"))))
    return boxes


# ---------------------------------------------------------------- inputs

def rectangle_program(width, height):
    """A closed-looking rectangle: four known feeds and three left turns."""
    steps = []
    for length in (width, height, width):
        steps += [Step("feed", length), Step("bend", angle=90.0)]
    steps += [Step("feed", height), Step("cut")]
    return BendProgram(steps, name="rectangle")


def rings_folder(folder):
    """A planar output folder (report.json, structure.json) of three orthogonal rings, no FreeCAD."""
    structure = ellipsoid_structure((100.0, 80.0, 60.0),
                                    [Plane((0, 0, 0), n) for n in ((0, 0, 1), (1, 0, 0), (0, 1, 0))], 48)
    material = load_material("steel-3mm")
    result, report = layer_and_report(structure, material)
    os.makedirs(folder, exist_ok=True)
    write_json(report, os.path.join(folder, "report.json"))
    write_json(result.structure.to_json(), os.path.join(folder, "structure.json"))
    return report


def step_crossings(report, step):
    """Independently of the layout: crossings of the step's wire with those placed before."""
    order = report["assembly_order"]
    new, placed = order[step - 1], set(order[:step - 1])
    return [(k, c) for k, c in enumerate(report["crossings"], start=1)
            if new in c["contours"] and (set(c["contours"]) - {new}) <= placed]


# ---------------------------------------------------------------- the booklet

@needs_poppler
def test_booklet_pages_name_each_step_wire_and_crossing(tmp_path):
    report = rings_folder(tmp_path / "rings")
    pdf = tmp_path / "rings" / "assembly.pdf"
    count = assembly_pdf(str(tmp_path / "rings"), str(pdf), "a4", "rings")
    texts = page_texts(pdf)
    order = report["assembly_order"]
    assert len(pypdf.PdfReader(str(pdf)).pages) == count == len(texts)
    assert "rings: assembly instructions" in texts[0]
    for wire in order:   # the parts list
        assert "wire %d" % wire in texts[0]
    for step, wire in enumerate(order, start=1):
        text = " ".join(texts[step].split())
        assert "Step %d of %d: wire %d" % (step, len(order), wire) in text
        for _, crossing in step_crossings(report, step):
            a, b = crossing["contours"]
            where = "wire %d and wire %d at (%.0f, %.0f, %.0f): " % (a, b, *crossing["point"])
            if crossing["top"] is not None:
                under = b if crossing["top"] == a else a
                assert where + "wire %d on top of wire %d" % (crossing["top"], under) in text
            else:
                assert where + "no contact force" in text
        if step > 1:
            assert step_crossings(report, step), "rings cross each other at every step"
    # cover + steps + templates: every later page is a template (or its bend table) of a wire,
    # the wires in assembly order, each with at least one page
    rest = texts[1 + len(order):]
    owners = []
    for text in rest:
        head = " ".join(text.split()[:4])
        assert head.startswith(("Template: wire", "Bend table: wire")), head
        owners.append(int(head.split("wire ")[1].split(",")[0].split()[0]))
    assert list(dict.fromkeys(owners)) == order
    assert len(texts) == 1 + len(order) + len(rest)
    assert_inside_margins(pdf, len(texts), (210.0, 297.0))


def assert_inside_margins(pdf, count, size):
    """No stroke and no word of any page reaches into the margin (1 mm for line caps)."""
    for number in range(count):
        for p in stroked_paths(pdf, number):
            assert p.min() >= MARGIN_MM - 1.0, (number, p.min(axis=0))
            assert (p <= np.array(size) - MARGIN_MM + 1.0).all(), (number, p.max(axis=0))
    for number, x0, y0, x1, y1 in word_boxes(pdf):
        assert x0 >= MARGIN_MM - 1.0 and y0 >= MARGIN_MM - 3.0, number
        assert x1 <= size[0] - MARGIN_MM + 1.0 and y1 <= size[1] - MARGIN_MM + 1.0, number


@needs_poppler
def test_template_is_true_scale_and_nothing_leaves_the_margins(tmp_path):
    part = Part(7, np.zeros((2, 3)), False, Plane((0, 0, 0), (0, 0, 1)), program=rectangle_program(80.0, 50.0))
    data = BookletData("known", "steel-3mm", [7], {7: part}, [])
    for paper, size in (("a4", (210.0, 297.0)), ("letter", (215.9, 279.4))):
        pdf = tmp_path / ("known-%s.pdf" % paper)
        from WireWorkbench.instructions.templates import template_pages
        write_pdf(template_pages(part, *size), str(pdf))
        assert np.allclose(page_size_mm(pdf), size, atol=0.01)
        paths = stroked_paths(pdf, 0)
        lengths = segments_mm(paths)
        # the scale bar (100 mm) and the rectangle's sides, measured in the PDF's own coordinates
        for true in (100.0, 80.0, 50.0):
            assert np.min(np.abs(lengths - true)) < 0.1, (true, sorted(lengths)[-8:])
        # the rectangle drawn: its corners make right angles, its perimeter is 260 mm
        perimeters = [np.linalg.norm(np.diff(p, axis=0), axis=1).sum() for p in paths]
        assert abs(max(perimeters) - 260.0) < 0.1
        assert_inside_margins(pdf, 1, size)
        text = " ".join(page_texts(pdf)[0].split())
        assert "Template: wire 7, 1:1" in text and "100 mm" in text
        assert "80.0" in text and "+90.0" in text     # the bend table: feed 80, bend +90


@needs_poppler
def test_a_large_wire_is_tiled_with_alignment_marks_that_coincide(tmp_path):
    part = Part(1, np.zeros((2, 3)), False, Plane((0, 0, 0), (0, 0, 1)),
                program=rectangle_program(420.0, 330.0))
    from WireWorkbench.instructions.templates import OVERLAP_MM, template_pages
    pages = template_pages(part, 210.0, 297.0)
    sheets = [p for p in pages if p.kind == "template"]
    assert len(sheets) >= 4
    pdf = tmp_path / "big.pdf"
    write_pdf(pages, str(pdf))
    texts = page_texts(pdf)
    assert "sheet 1 of %d" % len(sheets) in texts[0] and "numbered crosses coincide" in " ".join(texts[0].split())
    # a cross named V1 lies on two neighbouring sheets: same drawing point, shifted by one window
    positions = {}
    for number, page in enumerate(sheets):
        for item in page.items:
            if getattr(item, "text", "") == "V1":
                positions.setdefault(number, []).append((item.x, item.y))
    assert len(positions) >= 2
    first, second = sorted(positions)[:2]
    (x1, y1), (x2, y2) = positions[first][0], positions[second][0]
    # sheets 1 and 2 are neighbours in a row: the same cross, one window minus the overlap apart
    assert y1 == pytest.approx(y2, abs=1e-9)
    assert x1 - x2 == pytest.approx(210.0 - 2 * MARGIN_MM - OVERLAP_MM, abs=1e-9)
    assert_inside_margins(pdf, len(pages), (210.0, 297.0))


def test_booklet_refuses_malformed_input():
    with pytest.raises(WireWBError, match="no assembly order"):
        booklet_data({"assembly_order": []}, {"contours": []})
    with pytest.raises(WireWBError, match="malformed"):
        booklet_data({"assembly_order": [1], "crossings": [{"point": [0, 0, 0]}]}, {"contours": [{"id": 1}]})
    with pytest.raises(WireWBError, match="no contour"):
        booklet_data({"assembly_order": [4]}, {"contours": []})
    with pytest.raises(WireWBError, match="--paper must be one of"):
        assembly_pages(BookletData("x", "", [], {}, []), "a3")


def test_rest_shapes_and_programs_of_the_rest_stage_plug_in(tmp_path):
    """The "wires" of the rest stage (issue 9's report keys) and programs/<id>.json are used."""
    report = rings_folder(tmp_path)
    structure = json.loads((tmp_path / "structure.json").read_text())
    first = report["assembly_order"][0]
    rest = [[60 * math.cos(t), 40 * math.sin(t)] for t in np.linspace(0, 2 * math.pi, 40)[:-1]]
    report["wires"] = [{"id": first, "length": 321.0, "bends": 38, "cut_gap": 2.5, "rest": rest,
                        "target": structure["contours"][first - 1]["points"]}]
    data = booklet_data(report, structure, {report["assembly_order"][1]: rectangle_program(80, 50)})
    pages = assembly_pages(data)
    cover = " ".join(i.text for i in pages[0].items if hasattr(i, "text"))
    assert "321.0" in cover and "gap 2.5 mm" in cover
    template_texts = [" ".join(i.text for i in p.items if hasattr(i, "text")) for p in pages
                      if p.kind == "template"]
    assert any("the rest shape of wire %d" % first in t for t in template_texts)
    assert any("the wire its bend program makes" in t for t in template_texts)


# ---------------------------------------------------------------- the human-bending sheet

def tuned_from_fit(program, count=3):
    """A tuned-points list in the tune report's format, made from a fitted program: the machine
    bends its sharpest bends to a third of their angle, the person to the full angle."""
    bends = [k for k, s in enumerate(program.steps) if s.op == "bend"]
    chosen = sorted(sorted(bends, key=lambda k: -abs(program.steps[k].angle))[:count])   # the sharpest
    tuned = []
    for k in chosen:
        target = program.steps[k].angle
        program.steps[k].angle = round(target / 3, 1)
        tuned.append({"step": k, "s": None, "machine_angle": program.steps[k].angle,
                      "target_angle": target})
    return {"tuned_points": tuned}


@needs_poppler
def test_human_bending_sheet_reads_back_with_true_angles(tmp_path):
    program = rectangle_program(80.0, 50.0)
    program.steps[3].angle = 40.0   # the machine made the second corner at 40 degrees
    report = {"tuned_points": [{"step": 3, "machine_angle": 40.0, "target_angle": 90.0}]}
    pdf = tmp_path / "hb.pdf"
    assert human_bending_pdf(report, program, str(pdf)) == 2
    assert_inside_margins(pdf, 2, (210.0, 297.0))
    texts = [" ".join(t.split()) for t in page_texts(pdf)]
    assert "Tuned point 1 of 1: 130.0 mm from the start" in texts[1]   # 80 + 50 along the wire
    assert "Bend to +90.0 deg" in texts[1] and "50.0 deg counter-clockwise" in texts[1]
    assert "+40.0" in texts[0] and "+90.0" in texts[0]
    # the 1:1 template: the arriving arm is horizontal, the solid target arm at 90 degrees,
    # both as long as the straight wire beside the bend (50 and 80 mm, capped at 60 mm)
    arms = [p for p in stroked_paths(pdf, 1) if len(p) == 2 and abs(np.linalg.norm(p[1] - p[0]) - 50.0) < 0.1]
    assert arms, "the arriving arm (50 mm of straight wire before the bend)"
    centre = arms[0][1]
    outgoing = [p for p in stroked_paths(pdf, 1) if len(p) == 2 and np.allclose(p[0], centre, atol=0.01)]
    angles = sorted(math.degrees(math.atan2(*(p[1] - p[0])[::-1])) for p in outgoing)
    assert any(abs(a - 90.0) < 0.1 for a in angles) and any(abs(a - 40.0) < 0.1 for a in angles)


def test_human_bending_from_a_fitted_real_curve(tmp_path):
    from conftest import shared_path
    from WireWorkbench.cli.fit_cmd import fit_file
    curve = shared_path("curves", "2d", "lucide", "cat.svg")
    program = fit_file(curve, machine="tuneit-desktop", eps=0.6, scale=10.0).program
    report = tuned_from_fit(program)
    write_json(program.to_json(), str(tmp_path / "program.json"))
    write_json(report, str(tmp_path / "report.json"))
    assert main(["instructions", str(tmp_path), "--out", str(tmp_path / "hb.pdf"), "--paper", "letter"]) == 0
    reader = pypdf.PdfReader(str(tmp_path / "hb.pdf"))
    assert len(reader.pages) == 1 + len(report["tuned_points"])
    assert_inside_margins(tmp_path / "hb.pdf", len(reader.pages), (215.9, 279.4))
    assert np.allclose(page_size_mm(tmp_path / "hb.pdf"), (215.9, 279.4), atol=0.01)
    text = reader.pages[1].extract_text()
    point = report["tuned_points"][0]
    s = sum(st.length for st in program.steps[:point["step"]] if st.op in ("feed", "arc"))
    assert "%.1f mm from the start" % s in text
    assert "Bend to %+.1f deg" % point["target_angle"] in text


def test_human_bending_errors(tmp_path):
    program = rectangle_program(80.0, 50.0)
    with pytest.raises(WireWBError, match="not a bend"):
        human_bending_pdf({"tuned_points": [{"step": 0, "machine_angle": 1, "target_angle": 2}]},
                          program, str(tmp_path / "x.pdf"))
    with pytest.raises(WireWBError, match="malformed"):
        human_bending_pdf({"tuned_points": [{"step": 1}]}, program, str(tmp_path / "x.pdf"))
    with pytest.raises(WireWBError, match="no tuned points"):
        human_bending_pdf(None, program, str(tmp_path / "x.pdf"))
    assert not os.listdir(tmp_path)
    # the program's own "tuned" list serves when the report has none
    data = program.to_json()
    data["tuned"] = [{"step": 1, "machine_angle": 90.0, "target_angle": 80.0}]
    assert human_bending_pdf(None, from_json(data), str(tmp_path / "own.pdf")) == 2


# ---------------------------------------------------------------- the CLI

def test_cli_errors_are_one_line_and_write_nothing(tmp_path, capsys):
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "report.json").write_text('{"neither": 1}')
    cases = [([str(tmp_path / "none"), "--out", str(tmp_path / "a.pdf")], "holds no report.json"),
             ([str(tmp_path / "bad"), "--out", str(tmp_path / "a.pdf")], "neither a planar report"),
             ([str(tmp_path / "bad"), "--out", str(tmp_path / "a.txt")], "must name a .pdf"),
             ([str(tmp_path / "bad"), "--out", str(tmp_path / "no" / "a.pdf")], "does not exist"),
             ([str(tmp_path / "bad"), "--out", str(tmp_path / "a.pdf"), "--techdraw"], "give the .FCStd"),
             ([str(tmp_path / "missing.FCStd"), "--out", str(tmp_path / "a.pdf")], "no such file")]
    for argv, message in cases:
        assert main(["instructions"] + argv) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, err
    (tmp_path / "bad" / "report.json").write_text("{not json")
    assert main(["instructions", str(tmp_path / "bad"), "--out", str(tmp_path / "a.pdf")]) == 2
    assert "not valid JSON" in capsys.readouterr().err
    assert sorted(os.listdir(tmp_path)) == ["bad"]


@needs_poppler
def test_planar_instructions_and_the_document_give_the_same_booklet(tmp_path, freecad, capfd):
    from conftest import ROOT
    out = tmp_path / "planar"
    argv = ["planar", os.path.join(ROOT, "examples", "blob.obj"), "--plane", "z=40", "--plane", "x=0",
            "--plane", "y=0", "--plane", "origin=25,0,40 normal=1,0,0.4", "--spacing", "4",
            "--out", str(out), "--instructions", "--paper", "letter", "--machine", "none"]
    assert main(argv) == 0      # the layering's booklet (no wires made: the document has none either)
    pdf = out / "assembly.pdf"
    assert np.allclose(page_size_mm(pdf), (215.9, 279.4), atol=0.01)
    report = json.loads((out / "report.json").read_text())
    texts = page_texts(pdf)
    assert "blob: assembly instructions" in texts[0]
    assert len(texts) > 1 + len(report["assembly_order"])
    assert_inside_margins(pdf, len(texts), (215.9, 279.4))
    # the saved design: the same steps, and TechDraw pages written into it
    design = out / "design.FCStd"
    assert main(["instructions", str(design), "--out", str(tmp_path / "doc.pdf"), "--techdraw",
                 "--paper", "letter"]) == 0
    # headless TechDraw asked Qt for the application path without an application: one warning
    # line per ask on stderr (91 for this booklet) until a core application was made
    assert "applicationFilePath" not in capfd.readouterr().err
    doc_texts = page_texts(tmp_path / "doc.pdf")
    assert doc_texts == texts   # the same booklet, from the folder or from the document
    doc = freecad.openDocument(str(design), True)
    try:
        pages = [o for o in doc.Objects if o.TypeId == "TechDraw::DrawPage"]
        assert len(pages) == len(texts)
        symbol = pages[1].Views[0]
        assert symbol.TypeId == "TechDraw::DrawViewSymbol" and "Step 1 of" in symbol.Symbol
        assert list(symbol.EditableTexts) == [texts[1].split("\n")[0].strip()]   # the title, editable
        assert float(symbol.Scale) == 1.0 and pages[1].Template.Width.Value == pytest.approx(215.9)
    finally:
        freecad.closeDocument(doc.Name)


# ---------------------------------------------------------------- geometry of the layout

@settings(max_examples=30, deadline=None)
@given(st.floats(0.05, 1.0), st.floats(0, 2 * math.pi))
def test_a_lone_planar_wire_is_seen_face_on(z, azimuth):
    r = math.sqrt(1 - z * z)
    normal = np.array([r * math.cos(azimuth), r * math.sin(azimuth), z])
    u = np.cross(normal, [0.3, 0.5, 0.8])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    t = np.linspace(0, 2 * math.pi, 40, endpoint=False)
    ellipse = 50 * np.outer(np.cos(t), u) + 30 * np.outer(np.sin(t), v)
    best = views.best_direction([(ellipse, True)], [])
    assert math.degrees(math.acos(min(1.0, abs(best @ normal)))) < 15.0   # the candidates' spacing


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-50, 150), st.floats(-50, 150)), min_size=2, max_size=12))
def test_clipped_pieces_stay_in_the_window_and_keep_what_is_inside(points):
    points = np.array(points)
    box = (0.0, 0.0, 100.0, 100.0)
    pieces = clip_polyline(points, box)
    for piece in pieces:
        assert (piece >= -1e-9).all() and (piece <= 100 + 1e-9).all()
    dense = np.concatenate([np.linspace(a, b, 200) for a, b in zip(points[:-1], points[1:])])
    inside = dense[((dense >= 1e-6) & (dense <= 100 - 1e-6)).all(axis=1)]
    if len(inside) and pieces:
        from WireWorkbench.geometry.polyline import distance_to_polyline
        near = np.min([distance_to_polyline(inside, p, False) for p in pieces], axis=0)
        assert near.max() < 1e-6
    elif len(inside):
        pytest.fail("points inside the window but no piece kept")


def test_a_design_without_assembly_is_refused_and_left_unchanged(tmp_path, freecad, capsys):
    from conftest import ROOT
    from WireWorkbench.features.design import write_design
    from WireWorkbench.geometry.planes import parse_plane
    design = tmp_path / "sliced.FCStd"
    write_design(os.path.join(ROOT, "examples", "blob.obj"), [parse_plane("z=40"), parse_plane("x=0")],
                 str(design))
    before = design.read_bytes()
    assert main(["instructions", str(design), "--out", str(tmp_path / "a.pdf"), "--techdraw"]) == 2
    err = capsys.readouterr().err
    assert "has no assembly: run Solve layering and assembly" in err and len(err.strip().splitlines()) == 1
    assert design.read_bytes() == before and sorted(os.listdir(tmp_path)) == ["sliced.FCStd"]


def test_the_wire_below_a_crossing_is_cut_by_the_gap_on_each_side():
    from WireWorkbench.instructions.drawing import GAP_STEP_MM, with_gaps
    line = np.array([[0.0, 0.0], [100.0, 0.0]])
    pieces = with_gaps(line, False, [np.array([40.0, 0.0])], 2.0)
    assert len(pieces) == 2 and not any(closed for _, closed in pieces)
    (left, _), (right, _) = pieces
    assert left[0].tolist() == [0.0, 0.0] and right[-1].tolist() == [100.0, 0.0]
    assert 38.0 - GAP_STEP_MM <= left[-1][0] <= 38.0 and 42.0 <= right[0][0] <= 42.0 + GAP_STEP_MM
    # a closed square with one gap stays one piece that runs around the seam
    square = np.array([[0.0, 0.0], [50.0, 0.0], [50.0, 50.0], [0.0, 50.0]])
    (piece, closed), = with_gaps(square, True, [np.array([50.0, 25.0])], 3.0)
    assert not closed and np.linalg.norm(piece[0] - [50.0, 28.0]) <= GAP_STEP_MM + 1e-9
    assert np.linalg.norm(piece[-1] - [50.0, 22.0]) <= GAP_STEP_MM + 1e-9
    assert with_gaps(square, True, [], 3.0) == [(square, True)]
