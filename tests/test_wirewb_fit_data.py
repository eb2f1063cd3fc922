"""Fitting the shared curves (Table 1 style): 3D wires of Fabricable 3D Wire Art
at the paper's sizes, Lucide icons, a Quick, Draw! sketch, Hershey glyphs;
the exact DP against the paper's two-step baseline on each."""
import numpy as np
import pytest
from conftest import shared_path

from WireWorkbench.geometry import wire_io
from WireWorkbench.tuneit.fitting import fit_wire

EPS = 0.6


def fit_both(points, closed):
    dp = fit_wire(points, closed, "tuneit-desktop", EPS, "dp")
    baseline = fit_wire(points, closed, "tuneit-desktop", EPS, "baseline")
    return dp, baseline


def assert_dp_fabricable_and_not_worse(dp, baseline):
    assert dp.feasible, dp.problems
    assert dp.max_error <= EPS + 1e-9
    assert dp.replay_deviation() <= 1e-6
    assert dp.constrained_energy <= baseline.constrained_energy
    # here the DP is also below the baseline's plain energy, constraints ignored
    assert dp.energy <= baseline.energy + 1e-6


@pytest.mark.parametrize("name", ["bunny", "horse_bull", "skull_wineglass"])
def test_fab3dwire_curves_at_the_papers_size(name):
    """200 points, 2 m long (Table 1: 157 to 384 points, 2.0 to 4.5 m)."""
    suffix = "_0" if name == "horse_bull" else ""
    wire = wire_io.read_wires(shared_path("curves", "3d", "fab3dwire_%s_controls%s.obj" % (name, suffix)))[0]
    wire = wire_io.resampled(wire_io.scaled(wire, 2000.0 / wire.length()), 200)
    dp, baseline = fit_both(wire.points, True)
    assert_dp_fabricable_and_not_worse(dp, baseline)
    # Table 1 columns: 91 to 126 segments, mean error 0.249 to 0.648 mm in the paper
    assert 80 <= dp.counts["segments"] <= 130
    assert dp.counts["arcs"] >= 15
    assert dp.mean_error < 0.3
    # the two-step method leaves constraints broken on every one of these wires
    assert not baseline.feasible
    assert any("exceeds epsilon" in p for p in baseline.problems)


@pytest.mark.parametrize("icon", ["bird", "cat", "fish", "leaf", "bike"])
def test_lucide_icons_scaled_to_240_mm(icon):
    wires = wire_io.read_wires(shared_path("curves", "2d", "lucide", icon + ".svg"))
    wire = max(wires, key=lambda w: w.length())
    dp, baseline = fit_both(wire.points * 10.0, wire.closed)
    assert_dp_fabricable_and_not_worse(dp, baseline)
    assert dp.counts["segments"] < 40


def test_quickdraw_swan_stroke():
    strokes = wire_io.read_quickdraw(shared_path("curves", "2d", "quickdraw", "swan.ndjson"), 0)
    stroke = max(strokes, key=lambda w: w.length())
    dp, baseline = fit_both(stroke.points * 2.0, False)
    assert_dp_fabricable_and_not_worse(dp, baseline)
    assert dp.counts["arcs"] > 0


@pytest.mark.parametrize("glyph", ["S", "O"])
def test_hershey_glyphs(glyph):
    """Hershey glyphs are polylines on an integer grid; at 10 mm per unit their
    edges are long enough to bend as drawn, so the DP needs no more segments
    than the stroke has edges."""
    stroke = wire_io.read_hershey(shared_path("curves", "2d", "hershey", "scripts.jhf"), glyph)[0]
    dp, baseline = fit_both(stroke.points * 10.0, stroke.closed)
    assert_dp_fabricable_and_not_worse(dp, baseline)
    assert dp.counts["segments"] <= len(stroke.points) - 1 + stroke.closed


def test_readers_on_the_shared_files():
    loop = wire_io.read_wires(shared_path("curves", "3d", "repulsive_loop.obj"))
    assert len(loop) == 1 and loop[0].closed and len(loop[0].points) == 320
    jig = wire_io.read_wires(shared_path("curves", "3d", "fab3dwire_wirejig_dog_cat_input.obj"))[0]
    assert jig.closed and len(jig.points) == 2999           # last vertex repeats the first
    controls = wire_io.read_wires(shared_path("curves", "3d", "fab3dwire_bunny_controls.obj"))[0]
    sampled = wire_io.read_wires(shared_path("curves", "3d", "derived", "fab3dwire_bunny_sampled.obj"))[0]
    # the B-spline sampled here has the length of the provided dense sampling
    assert controls.length() == pytest.approx(sampled.length(), rel=2e-3)
    cat = wire_io.read_wires(shared_path("curves", "2d", "lucide", "cat.svg"))
    assert [w.closed for w in cat][:1] == [True] and len(cat) == 4
    assert np.ptp(cat[0].points[:, 0]) == pytest.approx(18.0, abs=0.2)   # viewBox units = mm


@pytest.mark.parametrize("model, count, length, curve", [
    ("Leaf", 345, 3429.8, "fab3dwire_guitar_coffee_controls.obj"),
    ("Motorbike", 384, 4488.8, "repulsive_sampleknot.obj")])
def test_table1_rows_are_within_eps_of_their_input_along_its_edges(model, count, length, curve):
    """The Tune-It Table 1 rows of bench/fitting.py (length capped at 3.5 m) whose arcs were
    farther from their input between its points than at them (0.648 and 0.606 mm, eps 0.6):
    the chain traced from its own geometry and the input within eps of each other both ways,
    and the reported error that distance."""
    from test_wirewb_fit_split import both_ways
    wire = wire_io.read_wires(shared_path("curves", "3d", curve))[0]
    wire = wire_io.resampled(wire_io.scaled(wire, min(length, 3500.0) / wire.length()), count)
    fit = fit_wire(wire.points, True, "tuneit-desktop", EPS)
    truth = both_ways(wire.points, True, fit.segments)
    assert fit.feasible and truth <= EPS + 1e-6
    assert truth - 1e-3 <= fit.max_error <= EPS + 1e-9
