"""TunedWire in a FreeCAD document (headless): planned from a FittedWire, saved, reopened,
recomputed without searching again; a wire no tuning frees leaves the document as it was."""
import json
import os

import pytest

from wirewb_tune_support import square_spiral


def spiral_points():
    from WireWorkbench.fabrication.bend_program import replay
    traced = replay(square_spiral(5, first=120.0))
    return [tuple(p) for p in traced.points]


def fitted_spiral(freecad, doc):
    """A drawn square spiral and its FittedWire for the desktop machine."""
    import Part
    from WireWorkbench.features.fitted_wire import make_fitted_wire
    drawn = doc.addObject("Part::Feature", "Spiral")
    drawn.Shape = Part.makePolygon([freecad.Vector(*p) for p in spiral_points()])
    fitted = make_fitted_wire(drawn, machine="tuneit-desktop", material="aluminium-1.5mm")
    doc.recompute()
    return fitted


def test_tuned_wire_from_a_fitted_spiral(freecad, tmp_path):
    from WireWorkbench.features.operations import in_transaction
    from WireWorkbench.features.tuned_wire import make_tuned_wire
    doc = freecad.newDocument("TuneDoc")
    try:
        fitted = fitted_spiral(freecad, doc)
        calls = []
        tuned = in_transaction(doc, "Plan machine bending",
                               lambda d: make_tuned_wire(fitted, progress=lambda f: calls.append(f)))
        doc.recompute()
        assert tuned.CollisionFree and tuned.TunedCount >= 1 and calls and calls[-1] == 1.0
        program = json.loads(tuned.BendProgram)
        assert len(program["tuned"]) == tuned.TunedCount
        assert tuned.TunedPoints[0].startswith("bend ")
        # machine shape, target shape, one ball per tuned point on each
        assert len(tuned.Shape.childShapes()) == 2 + 2 * tuned.TunedCount
        path = str(tmp_path / "tuned.FCStd")
        doc.saveAs(path)
    finally:
        freecad.closeDocument(doc.Name)
    doc = freecad.openDocument(path)
    try:
        tuned = doc.getObject("TunedWire")
        key = tuned.InputKey
        tuned.touch()
        doc.recompute()
        assert tuned.InputKey == key and tuned.CollisionFree and "Invalid" not in tuned.State
    finally:
        freecad.closeDocument(doc.Name)


def test_cancelled_plan_leaves_the_document_as_it_was(freecad):
    from WireWorkbench.errors import WireWBError
    from WireWorkbench.features.operations import in_transaction
    from WireWorkbench.features.tuned_wire import make_tuned_wire
    doc = freecad.newDocument("TuneCancel")
    try:
        fitted = fitted_spiral(freecad, doc)
        before = len(doc.Objects)
        with pytest.raises(WireWBError, match="cancelled"):
            in_transaction(doc, "Plan machine bending",
                           lambda d: make_tuned_wire(fitted, progress=lambda f: False))
        assert len(doc.Objects) == before
    finally:
        freecad.closeDocument(doc.Name)


def test_playback_shows_the_machine_and_the_made_wire(freecad):
    from WireWorkbench.features.tuned_wire import make_tuned_wire
    doc = freecad.newDocument("TunePlay")
    try:
        fitted = fitted_spiral(freecad, doc)
        tuned = make_tuned_wire(fitted)
        doc.recompute()
        assert tuned.PlaybackSteps == len(json.loads(tuned.BendProgram)["steps"])
        tuned.PlaybackStep = tuned.PlaybackSteps
        doc.recompute()
        solids = len(tuned.Shape.Solids)
        assert tuned.PlaybackCollision == "" and solids == 4   # the desktop machine's body
        tuned.PlaybackProgram = "design"
        doc.recompute()
        assert "hits" in tuned.PlaybackCollision and len(tuned.Shape.Solids) == solids + 1
        tuned.PlaybackStep = 0
        doc.recompute()
        assert len(tuned.Shape.childShapes()) == 2 + 2 * tuned.TunedCount
    finally:
        freecad.closeDocument(doc.Name)


def test_bend_points_edited_by_hand_update_the_wire_and_its_check(freecad):
    from WireWorkbench.features.tuned_wire import make_tuned_wire
    doc = freecad.newDocument("TuneEdit")
    try:
        fitted = fitted_spiral(freecad, doc)
        tuned = make_tuned_wire(fitted)
        doc.recompute()
        points = tuned.BendPoints
        steps = json.loads(fitted.BendProgram)["steps"]
        assert len(points) == sum(1 for step in steps if step["op"] == "bend")
        tuned_points = [p for p in points if p.Tuned]
        assert len(tuned_points) == tuned.TunedCount >= 1
        assert all(float(p.Distance) > 0 for p in points)
        # untune the tuned point: the machine would make the design, which collides
        point = tuned_points[0]
        point.MachineAngle = point.TargetAngle
        doc.recompute()
        assert not tuned.CollisionFree and tuned.TunedCount == len(tuned_points) - 1
        assert not point.Tuned
        program = json.loads(tuned.BendProgram)
        assert program["steps"][point.Step]["angle"] == float(point.TargetAngle)
        assert "hits" in json.loads(tuned.Report)["collision"]
        # another angle by hand: the program takes it and the check is redone
        point.MachineAngle = float(point.TargetAngle) - 50.0
        doc.recompute()
        assert json.loads(tuned.BendProgram)["steps"][point.Step]["angle"] == \
            float(point.TargetAngle) - 50.0
        assert tuned.TunedCount == len(tuned_points)
    finally:
        freecad.closeDocument(doc.Name)


def test_playback_shows_the_pins_furthest_position_just_after_a_bend(freecad, tmp_path, monkeypatch):
    """On a machine whose pin overshoots by 6 deg (springback offset), the frame just after a
    bend shows the made wire and the pin turned round the outlet by the pin's turn: the rest
    pose's points turned 6 deg further (checked here by rotating them by hand), the pin there."""
    import math
    import numpy as np
    from WireWorkbench.features.tuned_wire import make_tuned_wire
    from WireWorkbench.profiles import BUILTIN
    with open(os.path.join(BUILTIN, "machines", "tuneit-desktop.json")) as handle:
        desktop = json.load(handle)
    desktop.update(name="sprung-desktop", springback={"scale": 1.0, "offset_deg": 6.0})
    os.makedirs(tmp_path / "machines")
    (tmp_path / "machines" / "sprung-desktop.json").write_text(json.dumps(desktop))
    monkeypatch.setenv("WIREWB_PROFILES", str(tmp_path))
    doc = freecad.newDocument("TuneOvershoot")
    try:
        tuned = make_tuned_wire(fitted_spiral(freecad, doc), machine="sprung-desktop")
        doc.recompute()
        steps = json.loads(tuned.BendProgram)["steps"]
        bend = next(k for k, st in enumerate(steps) if st["op"] == "bend" and k > 0)
        angle = steps[bend]["angle"]

        def frame(overshoot):
            tuned.PlaybackOvershoot = overshoot
            tuned.PlaybackStep = bend + 1
            doc.recompute()
            line = tuned.Shape.childShapes()[0]
            return np.array([[v.X, v.Y, v.Z] for v in line.Vertexes]), tuned.Shape.Solids, tuned.PlaybackPose
        rest, rest_solids, rest_pose = frame(False)
        furthest, solids, pose = frame(True)
        assert rest_pose == "before step %d" % (bend + 1) and len(rest_solids) == 4
        assert pose == "bend at step %d: the pin at its furthest, %.1f deg (the wire keeps %.1f)" % (
            bend, abs(angle) + 6.0, abs(angle))
        turn = -math.copysign(math.radians(6.0), angle)
        by_hand = rest @ np.array([[math.cos(turn), math.sin(turn), 0.0], [-math.sin(turn), math.cos(turn), 0.0],
                                   [0.0, 0.0, 1.0]])
        assert len(solids) == 5 and np.abs(by_hand - furthest).max() < 1e-6
        pin = solids[4].BoundBox.Center
        home = math.copysign(2.0 + 0.75, angle)
        swing = -math.copysign(math.radians(abs(angle) + 6.0), angle)
        assert (pin.x, pin.y) == pytest.approx((7.0 * math.cos(swing) - home * math.sin(swing),
                                                7.0 * math.sin(swing) + home * math.cos(swing)), abs=1e-6)
    finally:
        freecad.closeDocument(doc.Name)
