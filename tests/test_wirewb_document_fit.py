"""FittedWire in a document, headless: parametric on epsilon and machine, saved and reopened."""
import json

import pytest

from WireWorkbench.fabrication.bend_program import from_json


@pytest.fixture
def doc(freecad):
    document = freecad.newDocument("WireWBFit")
    name = document.Name
    yield document
    if name in freecad.listDocuments():
        freecad.closeDocument(name)


def stadium(doc, freecad, radius=30.0):
    import Part
    V = freecad.Vector
    wire = doc.addObject("Part::Feature", "Stadium")
    wire.Shape = Part.Wire([Part.LineSegment(V(0, 0, 0), V(100, 0, 0)).toShape(),
                            Part.Arc(V(100, 0, 0), V(100 + radius, radius, 0), V(100, 2 * radius, 0)).toShape(),
                            Part.LineSegment(V(100, 2 * radius, 0), V(0, 2 * radius, 0)).toShape()])
    return wire


def test_fitted_wire_is_parametric_and_survives_save_and_reopen(doc, freecad, tmp_path):
    from WireWorkbench.features.fitted_wire import make_fitted_wire
    fitted = make_fitted_wire(stadium(doc, freecad))
    doc.recompute()
    assert (fitted.Segments, fitted.Lines, fitted.Arcs) == (3, 2, 1)
    assert list(fitted.SegmentKinds) == ["line", "arc", "line"]
    program = from_json(json.loads(fitted.BendProgram))
    assert program.machine == "tuneit-desktop" and [s.op for s in program.steps].count("arc") == 1
    fitted.Machine = "diwire"          # R_min 0: the same arc, now bent interpolated by another machine
    doc.recompute()
    assert from_json(json.loads(fitted.BendProgram)).machine == "diwire"
    path = str(tmp_path / "fit.FCStd")
    doc.saveAs(path)
    name = fitted.Name
    freecad.closeDocument(doc.Name)
    reopened = freecad.openDocument(path)
    try:
        again = reopened.getObject(name)
        again.touch()
        reopened.recompute()
        assert again.Segments == 3 and again.Machine == "diwire"
    finally:
        freecad.closeDocument(reopened.Name)


def test_tight_arc_is_strike_bent(doc, freecad):
    from WireWorkbench.features.fitted_wire import make_fitted_wire
    fitted = make_fitted_wire(stadium(doc, freecad, radius=10.0))   # below R_min = 20 mm
    doc.recompute()
    assert list(fitted.SegmentKinds) == ["line", "strike", "line"]


def test_a_solid_is_refused_with_a_message(doc, freecad):
    import Part
    from WireWorkbench.features.fitted_wire import make_fitted_wire
    box = doc.addObject("Part::Feature", "Box")
    box.Shape = Part.makeBox(10, 10, 10)
    fitted = make_fitted_wire(box)
    doc.recompute()
    assert "Invalid" in fitted.State or "Error" in fitted.State
