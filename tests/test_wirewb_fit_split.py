"""Issue 12: drawings split at corners the machine cannot bend, --scale before
flattening, strike-bent arcs measured as the machine's polygon, dense input
fitted with bounded work, a fit stopped from its progress callback."""
import json
import math
import os
import subprocess

import numpy as np
import pytest

from WireWorkbench.errors import WireWBError
from WireWorkbench.fabrication.exporters.common import arc_pieces
from WireWorkbench.geometry.polyline import distance_to_polyline
from WireWorkbench.geometry.wire_io import read_wires
from WireWorkbench.tuneit.fitting import chain_distances, fit_pieces, fit_wire, unbendable_corners
from WireWorkbench.tuneit.bending_setting import BendingMachine
from WireWorkbench.profiles import load_machine
from WireWorkbench.tuneit.segmentation import FitCancelled

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MACHINE = BendingMachine.from_profile(load_machine("tuneit-desktop"))
EPS = 0.6


def wirewb(*args):
    proc = subprocess.run([os.path.join(ROOT, "wirewb")] + [str(a) for a in args],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=300)
    return proc.returncode, proc.stdout.decode(), proc.stderr.decode()


def sampled(corners, step=1.0):
    """A polyline through corners, sampled every ``step`` mm."""
    out = []
    for a, b in zip(corners[:-1], corners[1:]):
        a, b = np.asarray(a, float), np.asarray(b, float)
        count = max(1, int(round(np.linalg.norm(b - a) / step)))
        out += [a + (b - a) * k / count for k in range(count)]
    return np.array(out + [np.asarray(corners[-1], float)])


def assert_within_eps(points, pieces):
    for piece, fit in pieces:
        assert fit.feasible and fit.max_error <= EPS + 1e-9
        assert chain_distances(piece.points, fit.segments, MACHINE).max() <= EPS + 1e-9


def test_a_cusp_splits_an_open_wire_into_two_pieces():
    # out 60 mm and back along a line 1 mm beside it: a 180 degree cusp at point 60
    points = sampled([(0, 0), (60, 0), (0, 1.0)])
    with pytest.raises(WireWBError, match="split the wire there"):
        fit_wire(points, False, MACHINE, EPS)
    pieces, corners = fit_pieces(points, False, MACHINE, EPS)
    assert [v for v, _ in corners] == [60] and corners[0][1] > 179
    assert [(p.first, p.last) for p, _ in pieces] == [(0, 60), (60, 120)]
    assert [f.counts["segments"] for _, f in pieces] == [1, 1]
    assert_within_eps(points, pieces)


def test_a_121_degree_corner_of_a_closed_icon_splits_it_into_one_open_piece():
    # a kite turning 121.6 deg at its tip (alpha_max is 110), 79.2 and 80 deg elsewhere
    half = math.radians(29.2)
    side = 100.0 * np.array([math.cos(half), math.sin(half)])
    tail = side[0] + side[1] / math.tan(math.radians(50))
    points = sampled([(0, 0), tuple(side), (tail, 0), (side[0], -side[1]), (0, 0)])[:-1]
    corners = unbendable_corners(points, True, MACHINE, EPS)
    assert [v for v, _ in corners] == [0] and corners[0][1] == pytest.approx(121.6)
    pieces, found = fit_pieces(points, True, MACHINE, EPS)
    assert len(pieces) == 1 and not pieces[0][0].closed and found == corners
    assert np.allclose(pieces[0][0].points[0], pieces[0][0].points[-1])   # from the tip round to it
    assert pieces[0][1].counts == {"segments": 4, "lines": 4, "arcs": 0}
    assert_within_eps(points, pieces)


def test_no_split_refuses_before_any_fitting():
    points = sampled([(0, 0), (60, 0), (0, 1.0)], step=0.25)
    calls = []
    with pytest.raises(WireWBError, match=r"doubles back on itself at point 240"):
        fit_pieces(points, False, MACHINE, EPS, split=False, progress=calls.append)
    assert not calls        # the DP never started


def test_a_multi_path_svg_gives_one_program_per_path(tmp_path):
    svg = tmp_path / "two.svg"
    svg.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="200mm" height="100mm" '
                   'viewBox="0 0 200 100"><path d="M 10 10 L 90 10 L 90 60"/>'
                   '<circle cx="150" cy="50" r="30"/></svg>')
    out, program = tmp_path / "fit.json", tmp_path / "program.json"
    code, stdout, stderr = wirewb("fit", svg, "--out", out, "--program", program)
    assert code == 0, stderr
    data = json.loads(out.read_text())
    assert len(data["pieces"]) == 2 and data["splits"] == []
    assert [p["counts"]["segments"] for p in data["pieces"]][0] == 2
    assert (tmp_path / "program-1.json").exists() and (tmp_path / "program-2.json").exists()
    assert not program.exists()
    code, _, _ = wirewb("fit", svg, "--wire", "0", "--out", out, "--program", program)
    assert code == 0 and "segments" in json.loads(out.read_text()) and program.exists()


def test_scale_applies_before_the_svg_is_sampled(tmp_path):
    small, big = tmp_path / "small.svg", tmp_path / "big.svg"
    path = "M 2 10 A 2 2 0 0 1 6 10 L 10 10 A 4 4 0 0 0 18 10"
    small.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="20mm" height="20mm" '
                     'viewBox="0 0 20 20"><path d="%s"/></svg>' % path)
    big.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="500mm" height="500mm" '
                   'viewBox="0 0 500 500"><path transform="scale(25)" d="%s"/></svg>' % path)
    assert np.allclose(read_wires(str(small), 25.0)[0].points, read_wires(str(big))[0].points)
    outputs = []
    for name, extra in ((small, ["--scale", "25"]), (big, [])):
        out = tmp_path / (name.stem + ".json")
        assert wirewb("fit", name, *extra, "--out", out)[0] == 0
        outputs.append(json.loads(out.read_text()))
    # the same points up to rounding, so chains of the same energy (ties may pick either)
    assert outputs[0]["energy"] == pytest.approx(outputs[1]["energy"], rel=1e-9)
    # sampled after scaling: 2 mm chords on the true arcs (r 50 and 100), not 25 times longer
    scaled = read_wires(str(small), 25.0)[0].points
    assert np.sort(np.linalg.norm(np.diff(scaled, axis=0), axis=1))[-2] <= 2.0 + 1e-9   # but the line
    on_first = scaled[np.linalg.norm(scaled[:, :2] - (100, -250), axis=1) < 60]
    assert np.abs(np.linalg.norm(on_first[:, :2] - (100, -250), axis=1) - 50).max() < 1e-3
    # the reported error is against the true curve: every sample of the scaled arcs within eps
    assert outputs[0]["max_error"] <= EPS


def test_a_strike_bent_arc_polygon_stays_within_eps():
    """Second computation: the exporters' own feeds and bends (arc_pieces)
    traced as a polygon, measured against the input both ways."""
    radius = 12.0
    angles = np.linspace(0, math.pi, 60)
    arc = np.column_stack([40 + radius * np.sin(angles), radius - radius * np.cos(angles)])
    points = np.vstack([np.column_stack([np.linspace(0, 40, 41)[:-1], np.zeros(40)]), arc])
    fit = fit_wire(points, False, MACHINE, EPS)
    strike = [s for s in fit.segments if s.method == "strike"]
    assert strike
    dense = np.column_stack([points, np.zeros(len(points))])
    for seg in strike:
        heading, position, corners = seg.tangent_in[:2], seg.start[:2].copy(), [seg.start[:2].copy()]
        turn = 1 if np.cross(seg.tangent_in, seg.centre - seg.start)[2] > 0 else -1
        for op, value in arc_pieces(seg.length, seg.sweep_deg, seg.strikes):
            if op == "feed":
                position = position + value * heading
                corners.append(position.copy())
            else:
                c, s = math.cos(math.radians(turn * value)), math.sin(math.radians(turn * value))
                heading = np.array([c * heading[0] - s * heading[1], s * heading[0] + c * heading[1]])
        polygon = np.column_stack([np.array(corners), np.zeros(len(corners))])
        assert np.allclose(polygon[-1], seg.end, atol=1e-6)
        covered = dense[seg.first:seg.last + 1]
        assert distance_to_polyline(covered, polygon, False).max() <= EPS + 1e-9
        assert distance_to_polyline(polygon, covered, False).max() <= EPS + 1e-9
        assert seg.error <= EPS + 1e-9


def test_dense_sampling_changes_neither_the_chain_nor_the_energy_much():
    # a rounded rectangle sampled every 1 mm and every 0.25 mm: same chain, same energy within 1 %
    corner = np.linspace(0, math.pi / 2, 40)
    quarter = np.column_stack([30 * np.cos(corner), 30 * np.sin(corner)])
    outline = np.vstack([quarter + (70, 30), quarter[::-1] * (-1, 1) + (-70, 30),
                         -quarter + (-70, -30), quarter[::-1] * (1, -1) + (70, -30)])
    fits = []
    for step in (1.0, 0.25):
        ring = sampled(list(map(tuple, np.vstack([outline, outline[:1]]))), step)[:-1]
        fits.append(fit_wire(ring, True, MACHINE, EPS))
    assert fits[0].counts == fits[1].counts == {"segments": 9, "lines": 5, "arcs": 4}
    assert fits[1].energy == pytest.approx(fits[0].energy, rel=0.01)


def test_a_fit_stopped_by_its_progress_callback_raises_fit_cancelled():
    points = sampled([(0, 0), (200, 0), (200, 100)], step=0.5)
    seen = []
    with pytest.raises(FitCancelled):
        fit_wire(points, False, MACHINE, EPS, progress=lambda f: seen.append(f) or len(seen) < 5)
    assert len(seen) == 5


def test_document_pieces_are_made_from_the_prepared_fits(freecad):
    import Part
    from WireWorkbench.features import fitted_wire
    doc = freecad.newDocument("WireWBSplit")
    try:
        V = freecad.Vector
        base = doc.addObject("Part::Feature", "Hook")
        base.Shape = Part.Wire([Part.LineSegment(V(0, 0, 0), V(60, 0, 0)).toShape(),
                                Part.LineSegment(V(60, 0, 0), V(0, 1, 0)).toShape()])
        doc.recompute()
        with pytest.raises(FitCancelled):
            fitted_wire.prepare_fits(base, [], "tuneit-desktop", "steel-3mm", EPS, "dp",
                                     progress=lambda fraction: False)
        assert [o.Name for o in doc.Objects] == ["Hook"]          # a Stop leaves the document alone
        plans = fitted_wire.prepare_fits(base, [], "tuneit-desktop", "steel-3mm", EPS, "dp")
        assert [piece for piece, _ in plans] == [0, 1]
        made = [fitted_wire.make_fitted_wire(base, piece=piece) for piece, _ in plans]
        doc.recompute()
        assert not fitted_wire.PREPARED                          # each execute took its fit
        assert [o.Label for o in made] == ["Fitted Hook piece 1", "Fitted Hook piece 2"]
        assert all(o.Segments == 1 and "Invalid" not in o.State for o in made)
        made[0].Epsilon = 0.5                                    # later recomputes fit afresh
        doc.recompute()
        assert made[0].Segments == 1
    finally:
        freecad.closeDocument(doc.Name)


# -- dense input: breaks chosen on thinned polylines, errors on every input point ------------

def traced(chain, step=0.05):
    """The chain as a polyline every ``step`` mm, from each segment's own geometry (ends, centre,
    axis, sweep), not from the fitter's distance code."""
    parts = []
    for seg in chain:
        count = max(2, int(math.ceil(seg.length / step)) + 1)
        if seg.kind == "line":
            parts.append(seg.start + np.linspace(0.0, 1.0, count)[:, None] * (seg.end - seg.start))
            continue
        radial = seg.start - seg.centre
        angle = np.linspace(0.0, math.radians(seg.sweep_deg), count)[:, None]
        parts.append(seg.centre + np.cos(angle) * radial + np.sin(angle) * np.cross(seg.axis, radial))
    return np.vstack(parts)


def both_ways(points, closed, chain, step=0.05):
    """The largest distance between the input polyline and the chain traced every ``step`` mm
    from each segment's own geometry, both ways: the traced chain to the input's edges, and the
    input's edges, traced every ``step`` mm too, to the traced chain (exact point to segment
    distances, to the traced segments at the 4 nearest traced points; near its largest the
    distance changes slowly along either curve, so the tracing misses little of it)."""
    from scipy.spatial import cKDTree
    from WireWorkbench.tuneit.simulation import segment_segment_distance   # a point: a segment of length 0
    trace = traced(chain, step)
    to_input = max(distance_to_polyline(trace[low:low + 2000], points, closed).max()
                   for low in range(0, len(trace), 2000))
    ring = np.vstack([points, points[:1]]) if closed else points
    along = [a + np.linspace(0.0, 1.0, int(math.ceil(np.linalg.norm(b - a) / step)) + 2)[:-1, None] * (b - a)
             for a, b in zip(ring[:-1], ring[1:])]
    on_input = np.vstack(along + [ring[-1:]])
    nearest = cKDTree(trace).query(on_input, k=4)[1]
    to_chain = np.full(len(on_input), np.inf)
    for first in (np.maximum(nearest - 1, 0), np.minimum(nearest, len(trace) - 2)):   # the segments either side
        for k in range(nearest.shape[1]):
            to_chain = np.minimum(to_chain, segment_segment_distance(on_input, on_input, trace[first[:, k]],
                                                                     trace[first[:, k] + 1]))
    return max(to_input, to_chain.max())


def test_thinning_keeps_every_dropped_vertex_within_its_gap():
    from WireWorkbench.tuneit.segmentation import thinned
    from test_wirewb_fit_properties import smooth_wire
    points = smooth_wire([(60, 30, 1, 0.5), (40, 1e6, 1, 0), (80, 25, -1, -1.0)], 0.3, False)
    keep, gap = thinned(points, 0.01, 3.5)
    assert keep[0] == 0 and keep[-1] == len(points) - 1 and len(keep) < len(points) / 3
    assert gap <= 0.01
    assert distance_to_polyline(points, points[keep], False).max() <= gap + 1e-12
    along = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))]
    assert np.diff(along[keep]).max() <= 3.5 + 1e-9


@pytest.mark.parametrize("name", ["rounded rectangle, 1,500 points", "3D curve at 0.4 mm"])
def test_dense_fit_is_within_eps_on_every_input_point_and_as_good_as_every_vertex(name):
    """The thinned DP (segmentation.dp_chain) against the same DP run on every input vertex
    (segmentation._refined_dp, as before issue 12's thinning): every input point within eps of
    the traced chain (a second computation), the reported error the true one, energy within 1 %."""
    from WireWorkbench.tuneit import segmentation
    from WireWorkbench.tuneit.fitting import open_in_longest_line, subdivided
    from test_wirewb_fit_properties import smooth_wire
    if name.startswith("rounded"):
        corner = np.linspace(0, math.pi / 2, 89)      # 0.71 mm apart, as the lines are
        quarter = np.column_stack([40 * np.cos(corner), 40 * np.sin(corner)])
        outline = np.vstack([quarter + (125, 80), quarter[::-1] * (-1, 1) + (-125, 80),
                             -quarter + (-125, -80), quarter[::-1] * (1, -1) + (125, -80)])
        ring = sampled(list(map(tuple, np.vstack([outline, outline[:1]]))), 0.714)[:-1]
        points, closed = np.column_stack([ring, np.zeros(len(ring))]), True
        assert 1450 <= len(points) <= 1550
    else:
        points, closed = smooth_wire([(90, 30, 1, 0.5), (60, 80, -1, 1.0), (90, 40, 1, -0.7),
                                      (70, 120, -1, 0.3)], 0.4, False), False
    fit = fit_wire(points, closed, MACHINE, EPS)
    truth = both_ways(points, closed, fit.segments)
    assert truth <= EPS + 1e-6
    assert fit.max_error == pytest.approx(truth, abs=1e-3)
    assert all(seg.error <= EPS + 1e-9 for seg in fit.segments) and fit.feasible
    dense = subdivided(points, closed, fit.max_edge)
    vertices = open_in_longest_line(dense, EPS, MACHINE.min_line_mm)[0] if closed else dense
    every = segmentation._refined_dp(vertices, MACHINE, EPS, MACHINE.min_line_mm, None,
                                     segmentation.break_points(vertices, MACHINE.min_line_mm / 2))
    assert fit.energy <= every.energy * 1.01
