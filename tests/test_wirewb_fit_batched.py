"""The batched candidate growth of the DP (issue 12) against a one-start-at-a-time
computation: chords grown from every break at once (segmentation.forward_chords),
G1 arcs grown from many starts and tangents at once (segmentation.grow_arcs), on
random 3D polylines; and the stuck-point refinement of the DP (_refined_dp) on a
shared curve whose detail needs breaks between the L_min / 2 points."""
import contextlib
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from WireWorkbench.geometry import wire_io
from WireWorkbench.profiles import load_machine
from WireWorkbench.tuneit import compiled_candidates, segmentation
from WireWorkbench.tuneit.bending_setting import BendingMachine
from WireWorkbench.tuneit.fitting import as_points, fit_wire, open_in_longest_line, subdivided
from WireWorkbench.tuneit.primitives import arc_errors, g1_arcs, line_errors

from test_wirewb_fit_known import stadium

MACHINE = BendingMachine.from_profile(load_machine("tuneit-desktop"))
EPS = 0.6
CURVES = os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data", "curves", "3d")
NO_NUMBA = pytest.mark.skipif(not compiled_candidates.available(), reason="numba not installed")
KERNELS = ["numpy", pytest.param("compiled", marks=NO_NUMBA)]


@contextlib.contextmanager
def arc_kernel(name):
    """segmentation's candidates by its numpy kernels or by compiled_candidates (hypothesis tests take
    no monkeypatch)."""
    was = compiled_candidates.ENABLED
    compiled_candidates.ENABLED = name == "compiled"
    try:
        yield
    finally:
        compiled_candidates.ENABLED = was


def wandering(steps, seed, drift=0.12):
    """A 3D polyline of about 1-3 mm steps whose heading drifts: lines and arcs of many reaches."""
    rng = np.random.default_rng(seed)
    heading, points = np.array([1.0, 0.0, 0.0]), [np.zeros(3)]
    for _ in range(steps):
        heading = heading + rng.normal(0.0, drift, 3)
        heading /= np.linalg.norm(heading)
        points.append(points[-1] + rng.uniform(1.0, 3.0) * heading)
    return np.array(points)


def reference_chords(points, weights, breaks, eps):
    """Per start: the ends up to the first chord with E > eps, one start at a time."""
    rows = []
    for j, a in enumerate(breaks[:-1]):
        for k, b in enumerate(breaks[j + 1:]):
            errors, dist = line_errors(points, a, np.array([b]))
            if errors[0] > eps:
                break
            rows.append((j, j + 1 + k, errors[0], float(dist[0] @ weights[a + 1:a + 1 + dist.shape[1]])))
    return rows


@pytest.mark.parametrize("kernel", KERNELS)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(20, 90), st.integers(0, 10 ** 6), st.booleans())
def test_chords_of_all_starts_at_once_equal_one_start_at_a_time(kernel, steps, seed, every_vertex):
    points = wandering(steps, seed)
    weights = segmentation.vertex_weights(points, 7.0)
    breaks = np.arange(len(points)) if every_vertex else segmentation.break_points(points, 4.0)
    with arc_kernel(kernel):
        first, last, length, error, sums = segmentation.forward_chords(points, weights, breaks, EPS, 0.0)
    got = sorted(zip(first.tolist(), last.tolist(), error.tolist(), sums.tolist()))
    expected = reference_chords(points, weights, breaks, EPS)
    assert [(f, l) for f, l, _, _ in got] == [(f, l) for f, l, _, _ in expected]
    assert np.allclose([g[2:] for g in got], [e[2:] for e in expected], atol=1e-9)
    assert np.allclose(length, np.linalg.norm(points[breaks[last]] - points[breaks[first]], axis=1))


def reference_arcs(points, weights, breaks, start, tangent, eps):
    """One start and tangent: the usable arcs up to the first end with E > eps."""
    found = []
    for end in range(start + 1, len(breaks)):
        arcs, valid = g1_arcs(points[breaks[start]], tangent, points[breaks[end]][None])
        if not valid[0]:
            continue   # on the tangent line: no arc, and the growth goes on
        errors, dist = arc_errors(points, breaks[start], np.array([breaks[end]]), arcs)
        if errors[0] > eps:
            break
        radius = arcs.radius[0]
        made = np.inf if radius < MACHINE.min_strike_radius_mm else errors[0] + (
            MACHINE.strike_gap(arcs.radius, arcs.sweep)[0] if radius < MACHINE.min_radius_mm else 0.0)
        if made <= eps:
            a = breaks[start]
            found.append((end, made, float(dist[0] @ weights[a + 1:a + 1 + dist.shape[1]])))
    return found


@pytest.mark.parametrize("kernel", KERNELS)
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(30, 160), st.integers(0, 10 ** 6), st.integers(1, 6), st.sampled_from([0.12, 0.02]))
def test_arcs_of_many_starts_and_tangents_at_once_equal_one_at_a_time(kernel, steps, seed, count, drift):
    # a small drift makes arcs reach over several windows of ends, and the sampled check of
    # _arc_window (every SAMPLE-th end and vertex first) cut windows in their middle
    points = wandering(steps, seed, drift)
    weights = segmentation.vertex_weights(points, 7.0)
    breaks = np.arange(len(points))
    rng = np.random.default_rng(seed)
    starts = rng.integers(1, len(points) - 2, count)
    # start tangents: the chord into each start, tilted a little (as a line's direction is)
    tangents = points[starts] - points[starts - 1] + rng.normal(0.0, 0.05, (count, 3))
    tangents /= np.linalg.norm(tangents, axis=1)[:, None]
    with arc_kernel(kernel):
        rows, ends_of, exits_of, sums_of = segmentation.grow_arcs(points, weights, breaks, starts, tangents, EPS,
                                                                  MACHINE)
    for row, (start, tangent) in enumerate(zip(starts, tangents)):
        ends, exits, sums = (a[rows == row] for a in (ends_of, exits_of, sums_of))
        expected = reference_arcs(points, weights, breaks, start, tangent, EPS)
        assert ends.tolist() == [e for e, _, _ in expected]
        assert np.allclose(sums, [s for _, _, s in expected], atol=1e-9)
        assert np.allclose(np.linalg.norm(exits, axis=1), 1.0)


def test_arcs_grown_one_end_at_a_time_under_a_tiny_cap_stay_small(monkeypatch):
    """Where CAP leaves room for one end per window of the numpy kernel (long reaches), the next
    window doubles what was measured, not the window asked for: before, the asked window doubled
    on every pass, and a motorbike piece of Table 1 asked for 22 x 16.8 M ends (2.75 GiB, then 24 GB)."""
    import tracemalloc
    monkeypatch.setattr(compiled_candidates, "ENABLED", False)
    points = wandering(200, 7, drift=0.01)     # a nearly straight wire: arcs reach far
    weights = segmentation.vertex_weights(points, 7.0)
    breaks = np.arange(len(points))
    starts = np.array([1, 2])
    tangents = points[starts + 1] - points[starts]
    tangents /= np.linalg.norm(tangents, axis=1)[:, None]
    expected = segmentation.grow_arcs(points, weights, breaks, starts, tangents, EPS, MACHINE)
    monkeypatch.setattr(segmentation, "CAP", 1)
    tracemalloc.start()
    found = segmentation.grow_arcs(points, weights, breaks, starts, tangents, EPS, MACHINE)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 20e6 and len(found[0]) > 10
    for got, want in zip(found, expected):
        assert np.allclose(got, want, atol=1e-9)


@pytest.fixture(scope="module")
def cat_row():
    """The Cat row of Tune-It Table 1 (bench/fitting.py): 314 points, 2,044 mm, closed."""
    path = os.path.join(CURVES, "fab3dwire_horse_bull_controls_1.obj")
    if not os.path.isfile(path):
        pytest.skip("shared curve missing: %s" % path)
    wire = wire_io.read_wires(path)[0]
    return wire_io.resampled(wire_io.scaled(wire, 2043.5 / wire.length()), 314).points


@NO_NUMBA
def test_compiled_loops_refill_their_buffers_where_rows_overflow_them(monkeypatch):
    # a nearly straight wire: each start's arcs and chords reach past 20 ends or more; with room for one
    # candidate per row the buffers overflow mid-row again and again, and the row starts over
    points = wandering(400, 5, drift=0.01)
    weights, breaks = segmentation.vertex_weights(points, 7.0), np.arange(len(points))
    starts = np.array([1, 2, 30])
    tangents = points[starts + 1] - points[starts]
    frames = segmentation._tangent_frames(tangents / np.linalg.norm(tangents, axis=1)[:, None])
    roomy = compiled_candidates.grow_arcs(points, weights, breaks, starts, frames, EPS)
    chords = compiled_candidates.grow_chords(points, weights, breaks, EPS, 0.0, len(breaks) - 1)
    monkeypatch.setattr(compiled_candidates, "ROW_ARCS", 1)
    monkeypatch.setattr(compiled_candidates, "ROW_CHORDS", 1)
    tight = compiled_candidates.grow_arcs(points, weights, breaks, starts, frames, EPS)
    assert np.bincount(roomy[0]).min() > 20 and np.bincount(chords[0]).max() > 20
    for got, want in zip(tight + compiled_candidates.grow_chords(points, weights, breaks, EPS, 0.0, len(breaks) - 1),
                         roomy + chords):
        assert np.array_equal(got, want)


@pytest.mark.parametrize("breakage", ["import", pytest.param("compile", marks=NO_NUMBA)])
def test_a_numba_that_fails_leaves_the_numpy_kernel_with_a_warning(breakage, monkeypatch):
    # a numba built for another numpy, or one that cannot compile the loop: the fit goes on
    import importlib.machinery
    import sys
    import types
    monkeypatch.setattr(compiled_candidates, "_KERNELS", [])
    monkeypatch.setattr(compiled_candidates, "_edge_error", getattr(compiled_candidates._edge_error, "py_func",
                                                              compiled_candidates._edge_error))
    if breakage == "import":
        broken = types.ModuleType("numba")   # found, but without what the loop needs
        broken.__spec__ = importlib.machinery.ModuleSpec("numba", None)
        monkeypatch.setitem(sys.modules, "numba", broken)
    else:
        monkeypatch.setattr(compiled_candidates, "_arcs", lambda *args: open(args[0]))
    with pytest.warns(UserWarning, match="fitting in numpy"):
        assert not compiled_candidates.available()
    fit = fit_wire(as_points(stadium(30.0, spacing=2.0)))
    assert [s.kind for s in fit.segments] == ["line", "arc", "line", "arc"]


@NO_NUMBA
def test_the_compiled_loop_loads_once_for_threads_asking_at_once(monkeypatch, recwarn):
    # the fit panel loads it in a thread while FreeCAD may recompute a fitted wire meanwhile
    import threading
    monkeypatch.setattr(compiled_candidates, "_KERNELS", [])
    got = []
    threads = [threading.Thread(target=lambda: got.append(compiled_candidates._compiled())) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(got) == 4 and got[0] is not None and all(kernel is got[0] for kernel in got)
    assert not [w for w in recwarn if "WireWorkbench" in str(w.message)]


@NO_NUMBA
def test_both_arc_kernels_fit_the_cat_row_alike(cat_row):
    # Table 1's Cat row (its L_min / 2 DP gets stuck, the L_min / 4 one refines): the compiled
    # loop and the numpy windows give the same chain, the same energy and errors
    fits = {}
    for kernel in ("numpy", "compiled"):
        with arc_kernel(kernel):
            fits[kernel] = fit_wire(cat_row, True)
    chains = [[(s.kind, s.first, s.last) for s in fits[k].segments] for k in ("numpy", "compiled")]
    assert chains[0] == chains[1] and len(chains[0]) > 50
    assert fits["compiled"].energy == pytest.approx(fits["numpy"].energy, rel=1e-12)
    assert fits["compiled"].max_error == pytest.approx(fits["numpy"].max_error, rel=1e-12)


def test_stuck_dp_refines_around_the_stuck_point_and_matches_every_vertex(cat_row):
    # at L_min / 2 no chain gets past a detail 702 mm along: the refined DP, allowed to
    # give up, says so at the same vertex as the DP on every vertex
    coarse = open_in_longest_line(subdivided(cat_row, True, 3.5), EPS, 3.5)[0]
    with pytest.raises(segmentation.Unreachable) as stuck:
        segmentation._refined_dp(coarse, MACHINE, EPS, 7.0, None, segmentation.break_points(coarse, 7.0),
                                 exhaustive=False, denser=segmentation.break_points(coarse, 3.5))
    with pytest.raises(segmentation.Unreachable) as every:
        segmentation._dp_over(coarse, MACHINE, EPS, 7.0, None, np.arange(len(coarse)))
    assert stuck.value.vertex == every.value.vertex
    along = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(coarse, axis=0), axis=1))]
    assert 690 < along[stuck.value.vertex] < 710
    # at L_min / 4 a chain exists; the refined DP finds one within 1 % of the DP on every vertex
    # (either side: the start tangents each DP keeps depend on its own chain energies)
    fine = open_in_longest_line(subdivided(cat_row, True, 1.75), EPS, 1.75)[0]
    refined = segmentation.dp_chain(fine, MACHINE, EPS, 7.0, None, 1.75)
    exact = segmentation._dp_over(fine, MACHINE, EPS, 7.0, None, np.arange(len(fine)))
    assert abs(refined.energy / exact.energy - 1.0) <= 0.01
    assert all(seg.error <= EPS + 1e-9 for seg in refined.chain)


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("radius", [30.0, 10.0])
def test_pruned_start_tangents_give_the_unpruned_dp_on_a_stadium(radius, kernel, monkeypatch):
    # known answer: two 100 mm lines and two half circles; the DP keeping MAX_TANGENTS start
    # tangents per break (directions MERGE_DEG apart, along the straight sides only) finds the
    # chain and the energy of the DP that grows arcs from every line's direction
    monkeypatch.setattr(compiled_candidates, "ENABLED", kernel == "compiled")
    points = as_points(stadium(radius, spacing=1.0 if radius < 20 else 2.0))
    pruned = segmentation.dp_chain(points, MACHINE, EPS, 7.0, None, 3.5)
    monkeypatch.setattr(segmentation, "MAX_TANGENTS", 10 ** 6)
    monkeypatch.setattr(segmentation, "MERGE_DEG", 0.0)
    monkeypatch.setattr(segmentation, "ALONG_RUNS", False)
    unpruned = segmentation.dp_chain(points, MACHINE, EPS, 7.0, None, 3.5)
    every = segmentation._dp_over(points, MACHINE, EPS, 7.0, None, np.arange(len(points)))
    assert [s.kind for s in pruned.chain] == ["line", "arc", "line", "arc"]
    assert pruned.energy == pytest.approx(unpruned.energy, rel=1e-9)
    assert pruned.energy == pytest.approx(every.energy, rel=1e-9)
    assert [s.radius for s in pruned.chain[1::2]] == pytest.approx([radius, radius], abs=0.05)


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("case", ["wandering 3", "wandering 11", "stadium"])
def test_arcs_grown_for_many_breaks_before_their_picks_give_the_dp_of_one_break_at_a_time(case, kernel,
                                                                                           monkeypatch):
    # _dp_over grows the arcs of every line into ARC_BREAKS breaks at once and makes those of
    # the lines start_tangents picks states later (breaks with more than MAX_TANGENTS lines, as
    # along the stadium's straight sides, wait for their picks): the same chain as growing
    # them break by break
    monkeypatch.setattr(compiled_candidates, "ENABLED", kernel == "compiled")
    points = as_points(stadium(30.0, spacing=2.0)) if case == "stadium" else \
        wandering(260, int(case.split()[1]), drift=0.05)
    batched = segmentation._dp_over(points, MACHINE, EPS, 7.0, None, np.arange(len(points)))
    for breaks in (1, 5):
        monkeypatch.setattr(segmentation, "ARC_BREAKS", breaks)
        single = segmentation._dp_over(points, MACHINE, EPS, 7.0, None, np.arange(len(points)))
        assert [(s.kind, s.first, s.last) for s in single.chain] == [(s.kind, s.first, s.last) for s in batched.chain]
        assert single.energy == pytest.approx(batched.energy, rel=1e-12)
    assert "arc" in [s.kind for s in batched.chain]


def around_a_circle(kind, count, seed):
    """Points about a circle of radius 20 mm, a little off its plane: ``turns`` go round it
    1.75 times (arcs that pass their start again), ``wide`` take steps up to 200 deg (more than
    pi: an infinite E), ``zigzag`` step back now and then."""
    rng = np.random.default_rng(seed)
    if kind == "turns":
        angles = np.linspace(0.0, 3.5 * np.pi, count)
    elif kind == "wide":
        angles = np.r_[0.0, np.cumsum(rng.uniform(0.3, 3.5, count - 1))]
    else:
        angles = np.r_[0.0, np.cumsum(rng.uniform(-0.4, 1.0, count - 1))]
    radius = 20.0 + rng.normal(0.0, 0.2, count)
    return np.column_stack([radius * np.cos(angles), radius * np.sin(angles), rng.normal(0.0, 0.1, count)])


def reference_decisions(points, tangent):
    """The arcs from vertex 0 along ``tangent`` to every later vertex, as primitives gives them:
    (valid, E of arc_errors, E as made: plus the strike gap below R_min, infinite below the
    strike-bending radius)."""
    arcs, valid = g1_arcs(points[0], tangent, points[1:])
    expected = arc_errors(points, 0, np.arange(1, len(points)), arcs)[0]
    strike = np.where(arcs.radius < MACHINE.min_radius_mm, MACHINE.strike_gap(arcs.radius, arcs.sweep), 0.0)
    return valid, expected, np.where(arcs.radius >= MACHINE.min_strike_radius_mm, expected + strike, np.inf)


def assert_window_decides_as_reference(points, tangent, eps):
    """_arc_window's decisions on the arcs of reference_decisions, up to the first failure
    (where the growth stops): E above eps (failed), E as made at most eps (usable); their sums."""
    valid, expected, made_expected = reference_decisions(points, tangent)
    along = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))]
    count = len(points)
    offsets = segmentation._FrameOffsets(points, np.array([0]), segmentation._tangent_frames(tangent[None]))
    errors, made, sums, _ = segmentation._arc_window(points, segmentation.vertex_weights(points, 7.0), along,
                                                     np.array([0]), offsets.upto(np.array([0]), count - 1),
                                                     np.arange(1, count)[None, :], eps, MACHINE)
    assert np.array_equal(errors[0] < 0, ~valid)
    fails = np.flatnonzero(valid & (expected > eps))
    upto = valid & (np.arange(count - 1) <= (fails[0] if len(fails) else count))
    assert np.array_equal(errors[0][upto] > eps, expected[upto] > eps)
    assert np.array_equal(made[0][upto] <= eps, made_expected[upto] <= eps)
    arcs, _ = g1_arcs(points[0], tangent, points[1:])
    dist = arc_errors(points, 0, np.arange(1, count), arcs)[1]
    assert np.allclose(sums[0][upto], (dist @ segmentation.vertex_weights(points, 7.0)[1:count])[upto], atol=1e-9)


def assert_compiled_grows_as_reference(points, tangent, eps):
    """compiled_candidates.grow_arcs from vertex 0 along ``tangent``: the arcs up to the first with E above
    eps, their E that of primitives.arc_errors; and grow_arcs by it, the usable ones and their
    sums as reference_arcs (one arc at a time)."""
    breaks, weights = np.arange(len(points)), segmentation.vertex_weights(points, 7.0)
    frames = segmentation._tangent_frames(tangent[None])
    _, ends, errors = compiled_candidates.grow_arcs(points, weights, breaks, np.array([0]), frames, eps)[:3]
    valid, expected, _ = reference_decisions(points, tangent)
    fails = np.flatnonzero(valid & (expected > eps))
    within = np.flatnonzero(valid & (expected <= eps) & (np.arange(len(expected)) < (fails[0] if len(fails) else
                                                                                       len(expected))))
    assert ends.tolist() == (within + 1).tolist()
    assert np.allclose(errors, expected[within], rtol=1e-9, atol=1e-12)
    with arc_kernel("compiled"):
        _, usable, _, sums = segmentation.grow_arcs(points, weights, breaks, np.array([0]), tangent[None], eps,
                                                    MACHINE)
    reference = reference_arcs(points, weights, breaks, 0, tangent, eps)
    assert usable.tolist() == [end for end, _, _ in reference]
    assert np.allclose(sums, [total for _, _, total in reference], atol=1e-9)


def assert_kernel_decides_as_reference(kernel, points, tangent, eps):
    (assert_compiled_grows_as_reference if kernel == "compiled" else assert_window_decides_as_reference)(
        points, tangent, eps)


@pytest.mark.parametrize("kernel", KERNELS)
@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["turns", "wide", "zigzag"]), st.integers(3, 40), st.integers(0, 10 ** 6),
       st.floats(0.0, 0.3))
def test_arc_kernels_decide_as_primitives_arc_errors_around_circles(kernel, kind, count, seed, tilt):
    # the numpy kernel (_arc_window) takes the steps' cross products and a bound on E, measuring
    # edge by edge only where the bound leaves a decision open; the compiled loop measures E
    # edge by edge; primitives.arc_errors takes angles and edges: the same decisions (and the
    # compiled loop's E the same) on arcs passing their start again, with steps of more than pi
    # and with steps back, at eps from none to all arcs failing (radii about 20 mm: about half
    # of the arcs are strike-bent, R_min 20 mm)
    points = around_a_circle(kind, count, seed)
    tangent = np.array([0.0, 1.0, tilt]) / np.hypot(1.0, tilt)
    _, expected, made_expected = reference_decisions(points, tangent)
    values = np.unique(np.r_[expected, made_expected][np.isfinite(np.r_[expected, made_expected])])
    between = (values[:-1] + values[1:]) / 2.0   # eps between two values: no tie for rounding to decide
    for eps in np.r_[0.6, between[::max(1, len(between) // 6)], 1e9]:
        assert_kernel_decides_as_reference(kernel, points, tangent, eps)


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("radius", [12.0, 13.0, 14.0, 15.0, 16.0, 17.0])
def test_strike_bent_arcs_are_usable_where_primitives_say(radius, kernel):
    # a review found strike-bent arcs (radius below R_min) dropped where eps - gap + gap rounds
    # one unit above eps: six 2 mm chords of the circle, then three of 10 mm, 0.05 mm off it
    chords = np.r_[[2.0] * 6, [10.0] * 3]
    angles = np.r_[0.0, np.cumsum(2.0 * np.arcsin(chords / (2.0 * radius)))]
    for seed in range(40):
        off = np.r_[0.0, np.random.default_rng(seed).uniform(-0.05, 0.05, len(angles) - 2), 0.0]
        points = np.column_stack([(radius + off) * np.cos(angles), (radius + off) * np.sin(angles),
                                  np.zeros(len(angles))])
        assert_kernel_decides_as_reference(kernel, points, np.array([0.0, 1.0, 0.0]), EPS)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10 ** 6), st.lists(st.sampled_from([-3, -1, 1, 1, 2, 5, 12]), min_size=1, max_size=8))
def test_frame_offsets_kept_across_windows_equal_those_computed_at_once(seed, steps):
    # grow_arcs' windows ask for the offsets up to a growing width of fewer and fewer rows: kept
    # from window to window, they are those of the rows computed in one go
    rng = np.random.default_rng(seed)
    points = np.cumsum(rng.normal(0.0, 3.0, (60, 3)), axis=0)
    apex = rng.integers(0, 59, 8)
    tangents = rng.normal(size=(8, 3))
    frames = segmentation._tangent_frames(tangents / np.linalg.norm(tangents, axis=1)[:, None])
    offsets, rows, width = segmentation._FrameOffsets(points, apex, frames), np.arange(8), 0
    for step in steps:
        width = max(1, width + step)   # the rows left may reach less far than the last window's
        got = offsets.upto(rows, width)
        # one product over the whole width (of two vertices at least: matmul rounds one column
        # differently), as grow_arcs computed them before it kept them
        index = np.minimum(apex[rows, None] + 1 + np.arange(max(width, 2))[None, :], len(points) - 1)
        relative = points[index] - points[apex[rows]][:, None, :]
        expected = np.matmul(frames[rows], relative.transpose(0, 2, 1)).transpose(1, 0, 2)[:, :, :width]
        assert got.shape == (3, len(rows), width)
        assert np.array_equal(got, expected)   # to the last bit, also after a window one vertex wider
        rows = rows[rng.random(len(rows)) < 0.7] if len(rows) > 1 else rows


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 70000), max_size=300), st.integers(0, 3))
def test_by_key_is_the_stable_argsort(keys, slack):
    # 16-bit radix keys where every key fits, the plain stable sort where one does not
    keys = np.array(keys, dtype=int)
    bound = int(keys.max(initial=0)) + 1 + slack
    assert np.array_equal(segmentation._by_key(keys, bound), np.argsort(keys, kind="stable"))
    for edge in (1 << 16, (1 << 16) + 1):
        small = keys % edge
        assert np.array_equal(segmentation._by_key(small, edge), np.argsort(small, kind="stable"))


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.integers(-20, 20), st.integers(-20, 20), st.integers(-5, 5)), min_size=1, max_size=12),
       st.booleans(), st.sampled_from([0.7, 3.5, 50.0]))
def test_subdivided_splits_each_edge_evenly(corners, closed, max_edge):
    # one edge at a time, as a reader would: k = ceil(length / max_edge) (at least 1) equal pieces;
    # open wires end on their last point, closed ones before coming back to the first
    points = np.array(corners, dtype=float)
    ring = np.vstack([points, points[:1]]) if closed else points
    expected = []
    for start, end in zip(ring[:-1], ring[1:]):
        pieces = max(1, int(np.ceil(np.linalg.norm(end - start) / max_edge)))
        expected += [start + (end - start) * k / pieces for k in range(pieces)]
    if not closed:
        expected.append(ring[-1])
    assert np.allclose(subdivided(points, closed, max_edge), np.array(expected).reshape(-1, 3), rtol=0.0, atol=1e-12)


def test_fan_distances_take_integer_points():
    # it divides its arrays in place: integer input is made float first
    from WireWorkbench.geometry.polyline import fan_distances
    assert fan_distances([0, 0, 0], [[1, 1, 0]], [[2, 0, 0]]).tolist() == [[1.0]]


def reference_start_tangents(into, value, direction, cos_merge, count):
    """start_tangents one line at a time: the best, then the best left outside its merge angle."""
    remaining = [line for line in sorted(into, key=lambda line: value[line]) if np.isfinite(value[line])]
    taken = []
    while remaining and len(taken) < count:
        best = remaining.pop(0)
        taken.append(best)
        remaining = [line for line in remaining if direction[line] @ direction[best] < cos_merge]
    return taken


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 100), st.integers(0, 10 ** 6), st.sampled_from([0.1, 2.0, 20.0]), st.integers(1, 12))
def test_start_tangents_equal_the_one_at_a_time_pick(lines, seed, merge_deg, count):
    # clustered directions, some values infinite (lines no chain reaches), ties in value
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(3, 3))
    direction = centres[rng.integers(0, 3, lines)] + rng.normal(0.0, 0.02, (lines, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    value = np.where(rng.random(lines) < 0.2, np.inf, rng.integers(0, 5, lines).astype(float))
    into = rng.permutation(lines)
    cos_merge = np.cos(np.radians(merge_deg))
    got = segmentation.start_tangents(into, value, direction, cos_merge, count)
    assert list(got) == reference_start_tangents(into, value, direction, cos_merge, count)
    # _apart per break (lines grouped by a random end), and the pick it allows without angles
    ends = rng.integers(0, 4, lines)
    by_end, bounds = segmentation._grouped(ends, 3)
    apart = segmentation._apart(by_end, bounds, direction, cos_merge, 24)
    for end in range(4):
        group = by_end[bounds[end]:bounds[end + 1]]
        gram = direction[group] @ direction[group].T
        close = (gram >= cos_merge) & ~np.eye(len(group), dtype=bool)
        assert apart[end] == (len(group) < 2 or len(group) <= 24 and not close.any())   # at most 24: _apart's most
        if apart[end]:
            assert list(segmentation.start_tangents(group, value, direction, cos_merge, count, True)) == \
                reference_start_tangents(group, value, direction, cos_merge, count)


def reference_break_points(points, spacing):
    """Each vertex kept when the next one is farther than spacing along the wire from the last kept."""
    along = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))]
    kept, last = [0], 0.0
    for vertex in range(1, len(points) - 1):
        if along[vertex + 1] - last > spacing * (1 + 1e-9):
            kept.append(vertex)
            last = along[vertex]
    return kept + [len(points) - 1]


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 80), st.integers(0, 10 ** 6), st.sampled_from([0.0, 0.5, 1.75, 3.5, 7.0, 50.0]))
def test_break_points_keep_the_last_vertex_within_spacing_of_the_last_kept(count, seed, spacing):
    # uneven steps, some far below the spacing
    rng = np.random.default_rng(seed)
    points = np.cumsum(rng.uniform(0.1, 3.0, (count, 3)) * rng.choice([1.0, 0.01], (count, 1)), axis=0)
    assert segmentation.break_points(points, spacing).tolist() == reference_break_points(points, spacing)


def test_the_finer_level_starts_from_the_stuck_levels_breaks_within_1_percent(cat_row, monkeypatch):
    # Cat of Table 1: no chain at L_min / 2 (stuck 702 mm along); the L_min / 4 level's first DP
    # breaks at the L_min / 2 points and at every point around the stuck one, then around the
    # joints: fewer breaks than points, an energy within 1 % of the DP on every point, every
    # input point within eps
    from WireWorkbench.tuneit.fitting import fit_wire
    counts = []
    real = segmentation._dp_over

    def counting(points, machine, eps, spacing, progress, breaks):
        counts.append((len(breaks), len(points)))
        return real(points, machine, eps, spacing, progress, breaks)

    monkeypatch.setattr(segmentation, "_dp_over", counting)
    started = fit_wire(cat_row, True, MACHINE, EPS)
    monkeypatch.setattr(segmentation, "FROM_STUCK", False)
    every = fit_wire(cat_row, True, MACHINE, EPS)
    assert started.max_edge == every.max_edge == 1.75
    breaks, points = counts[1]   # counts[0]: the stuck L_min / 2 level, every point a break
    assert counts[0][0] == counts[0][1] and breaks < 0.6 * points
    assert counts[-1] == (points, points)   # the last run, FROM_STUCK off: every point a break
    assert abs(started.energy / every.energy - 1.0) <= 0.01
    assert started.max_error <= EPS + 1e-9 and started.feasible


@pytest.mark.parametrize("case", ["wandering 3", "wandering 11", "stadium", "cat L_min / 4"])
def test_recursion_steps_over_a_shortest_line_of_breaks_give_the_dp_of_one_break_at_a_time(case, monkeypatch,
                                                                                          cat_row):
    # no line spans fewer than _step_breaks breaks (3 to 4 here), so _dp_over takes that many
    # breaks per step of its recursion: the same chain and energy as one break per step
    if case == "cat L_min / 4":
        points = open_in_longest_line(subdivided(cat_row, True, 1.75), EPS, 1.75)[0]
    elif case == "stadium":
        points = as_points(stadium(30.0, spacing=2.0))
    else:
        points = wandering(260, int(case.split()[1]), drift=0.05)
    steps = []
    real = segmentation._step_breaks
    monkeypatch.setattr(segmentation, "_step_breaks", lambda lines, m: steps.append(real(lines, m)) or steps[-1])
    several = segmentation._dp_over(points, MACHINE, EPS, 7.0, None, np.arange(len(points)))
    monkeypatch.setattr(segmentation, "_step_breaks", lambda lines, m: 1)
    single = segmentation._dp_over(points, MACHINE, EPS, 7.0, None, np.arange(len(points)))
    assert steps[0] >= 3
    assert [(s.kind, s.first, s.last) for s in single.chain] == [(s.kind, s.first, s.last) for s in several.chain]
    assert single.energy == pytest.approx(several.energy, rel=1e-12)


def test_recursion_steps_over_several_breaks_get_stuck_where_one_break_at_a_time_does(cat_row, monkeypatch):
    # Cat at L_min / 2: no chain gets past the detail 702 mm along; taking 3 breaks per step
    # (no line spans fewer) the DP says so at the same vertex as one break at a time
    coarse = open_in_longest_line(subdivided(cat_row, True, 3.5), EPS, 3.5)[0]
    assert segmentation._step_breaks(segmentation.line_candidates(
        coarse, segmentation.vertex_weights(coarse, 7.0), np.arange(len(coarse)), EPS, 7.0), len(coarse)) == 3
    stuck = []
    for step in (None, 1):
        if step:
            monkeypatch.setattr(segmentation, "_step_breaks", lambda lines, m: step)
        with pytest.raises(segmentation.Unreachable) as raised:
            segmentation._dp_over(coarse, MACHINE, EPS, 7.0, None, np.arange(len(coarse)))
        stuck.append((raised.value.vertex, str(raised.value)))
    assert stuck[0] == stuck[1]


def polygon_of_long_edges():
    """A closed 3D 40-gon of 20 to 28 mm edges split to 3.5 mm or less (as Ma of Table 1), opened."""
    turns = np.linspace(0.0, 2.0 * np.pi, 41)[:-1]
    corners = np.column_stack([180.0 * np.cos(turns), 120.0 * np.sin(turns), 15.0 * np.sin(3.0 * turns)])
    return open_in_longest_line(subdivided(corners, True, 3.5), EPS, 3.5)[0]


def _arc_rows(monkeypatch):
    """Count the rows (start, tangent) segmentation.grow_arcs grows, into the list returned."""
    rows, real = [], segmentation.grow_arcs

    def counting(points, weights, breaks, starts, tangents, eps, machine):
        rows.append(len(starts))
        return real(points, weights, breaks, starts, tangents, eps, machine)

    monkeypatch.setattr(segmentation, "grow_arcs", counting)
    return rows


def test_lines_along_one_direction_into_a_break_share_their_arcs_and_give_the_same_dp(monkeypatch):
    # a polygon of 20 to 28 mm edges split to 3.5 mm or less (as Ma of Table 1): the chords into a break
    # from the points of its input edge all run along that edge, so their arcs are the same; they
    # grow once (fewer rows), for the line start_tangents picks: the chain and energy of the DP
    # growing every line's arcs
    points = polygon_of_long_edges()
    rows = _arc_rows(monkeypatch)
    shared = segmentation._dp_over(points, MACHINE, EPS, 7.0, None, np.arange(len(points)))
    shared_rows, rows[:] = sum(rows), []
    monkeypatch.setattr(segmentation, "SAME_DIRECTION", 0.0)
    own = segmentation._dp_over(points, MACHINE, EPS, 7.0, None, np.arange(len(points)))
    assert shared_rows < 0.9 * sum(rows)
    assert [(s.kind, s.first, s.last) for s in shared.chain] == [(s.kind, s.first, s.last) for s in own.chain]
    assert shared.energy == pytest.approx(own.energy, rel=1e-9)
    assert "arc" in [s.kind for s in shared.chain]


@pytest.mark.parametrize("radius", [30.0, 12.0])
def test_arcs_along_long_straight_runs_only_give_the_unpruned_dp_on_a_stadium(radius, monkeypatch):
    # known answer: a stadium whose 100 mm sides are single input edges, split to 3.5 mm points
    # (straight runs of 100 mm): two lines and two half circles of the radius; the DP that starts
    # arcs inside the runs from the lines along them only (_arc_leads) finds the chain and the
    # energy of the DP starting them from every line, growing fewer arcs
    x, y = stadium(radius, spacing=2.0).T
    inside_sides = (np.isclose(y, 0.0) | np.isclose(y, 2.0 * radius)) & (x > 1e-9) & (x < 100.0 - 1e-9)
    points = as_points(subdivided(np.column_stack([x, y])[~inside_sides], False, 3.5))
    rows = _arc_rows(monkeypatch)
    pruned = segmentation._dp_over(points, MACHINE, EPS, 7.0, None, np.arange(len(points)))
    pruned_rows, rows[:] = sum(rows), []
    monkeypatch.setattr(segmentation, "ALONG_RUNS", False)
    unpruned = segmentation._dp_over(points, MACHINE, EPS, 7.0, None, np.arange(len(points)))
    assert [s.kind for s in pruned.chain] == ["line", "arc", "line", "arc"]
    assert [(s.kind, s.first, s.last) for s in pruned.chain] == [(s.kind, s.first, s.last) for s in unpruned.chain]
    assert pruned.energy == pytest.approx(unpruned.energy, rel=1e-9)
    assert [s.radius for s in pruned.chain[1::2]] == pytest.approx([radius, radius], abs=0.05)
    assert pruned_rows < 0.9 * sum(rows)


def test_arcs_along_long_input_edges_only_cost_little_on_a_polygon_of_long_edges(monkeypatch):
    # the 3D polygon of 20 to 28 mm edges split to points (as Ma of Table 1, whose energy it costs
    # +0.07 %): arcs start inside an edge from the lines along it only; half the arc rows or fewer
    # grow, the energy within 0.5 % of the DP starting them from every line, every segment
    # within eps, measured again on every point
    points = polygon_of_long_edges()
    rows = _arc_rows(monkeypatch)
    pruned = segmentation._dp_over(points, MACHINE, EPS, 7.0, None, np.arange(len(points)))
    pruned_rows, rows[:] = sum(rows), []
    monkeypatch.setattr(segmentation, "ALONG_RUNS", False)
    unpruned = segmentation._dp_over(points, MACHINE, EPS, 7.0, None, np.arange(len(points)))
    assert pruned_rows <= 0.5 * sum(rows)
    assert unpruned.energy <= pruned.energy <= 1.005 * unpruned.energy
    assert "arc" in [s.kind for s in pruned.chain]
    for seg in pruned.chain:
        assert np.all(segmentation._interior_distances(seg, points) <= EPS + 1e-9)
