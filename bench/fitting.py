"""Benchmark: fitting wires with fabricable lines and arcs (Tune-It section 4).

Density and length sweeps (issue 12): drawings made here of lines and
circles (a 1,071 mm rounded rectangle), a spiral and an epitrochoid; the
rectangle resampled to 350 .. 5,600 points, a half ellipse (242 mm) at 2,500 ..
20,000 points, a serpentine of 2 .. 16 periods at 1 mm; and a scale sweep: the outline of the shared leaf icon scaled 10 .. 160
times (0.56 to 8.9 m), sampled as --scale reads it (a drawing whose features grow
with it); each fitted by ``fit_wire`` and by the exact DP it replaced
and by the fitter of BEFORE (both loaded from git by bench/exact_dp.py) in the same process: CPU time
(time.process_time, the least of SWEEP_RUNS fits; the exact DP once), peak traced memory
(tracemalloc, a separate run), the
growth exponent (least-squares slope of log time over log size) and the
energy of both.

Table 1 rows: inputs of the paper's sizes: eight shared 3D curves, each resampled to the
point count and scaled to the length of one row of Tune-It's Table 1 (157 to
384 points; lengths capped at 3.5 m as the issue asks).  Each is fitted by the
exact DP (wirewb's method) and by the paper's two-step baseline in the same
process, best of three runs each (time.perf_counter around fit_wire).  The
DP's time is set against the paper's Fit + GR of the same row of Table 2
(C++ on an i7-13700; ours is Python and numpy on this machine).

Run: PYTHONPATH=. /usr/bin/python3 bench/fitting.py  (writes bench/RESULTS-fitting.md)
     PYTHONPATH=. /usr/bin/python3 bench/fitting.py --rows [Cat ...]  (the Table 1 rows only, in CPU
     seconds against the fitter of BEFORE (least of ROW_RUNS runs of the two in turn), the exact
     DP and the unpruned DP (one run each): the section ROWS_TITLE of bench/RESULTS-fitting.md,
     which a full run keeps)
"""
import json
import math
import os
import platform
import subprocess
import sys
import time
import tracemalloc

import numpy as np

from growth import exponent

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from WireWorkbench.errors import WireWBError  # noqa: E402
from WireWorkbench.geometry import wire_io  # noqa: E402
from WireWorkbench.tuneit import compiled_candidates, segmentation  # noqa: E402
from WireWorkbench.tuneit.fitting import fit_wire, subdivided  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import exact_dp  # noqa: E402

SHARED = os.environ.get("WIREWB_SHARED_DATA", os.path.join(os.path.dirname(ROOT), "shared", "data"))
EPS = 0.6
REPEATS = 2
ROW_RUNS = 5           # --rows: fit_wire and the fitter of BEFORE in turn, the least CPU time of each
SWEEP_RUNS = 2         # sweeps: the least CPU time of this many fits (single runs swing on a shared machine)
DENSITIES = (350, 700, 1500, 2800, 5600)
EXACT_DENSITIES = (350, 500, 700, 1000)     # the exact DP takes 20 s at 1,000 points
PERIODS = (2, 4, 8, 16)
SCALES = (10, 20, 40, 80, 160)     # the leaf's scale sweep
ELLIPSE_POINTS = (2500, 5000, 10000, 20000)   # the curved density sweep
EXACT_PERIODS = (2, 4, 8)
MAX_LENGTH_MM = 3500.0
BEFORE = "e34f7f7"     # main at the start of session 10: the numpy arc kernel only (before compiled_candidates)
ROWS_TITLE = "## Table 1 rows in CPU seconds (issue 12)"
RESULTS = os.path.join(ROOT, "bench", "RESULTS-fitting.md")

# (Table 1/2 row: points, length mm, paper Fit + GR s) -> shared curve standing in for it
ROWS = [
    ("Bird", 340, 2473.5, 5.01 + 0.32, "fab3dwire_bunny_controls.obj"),
    ("Bull", 313, 3307.8, 2.03 + 0.24, "fab3dwire_horse_bull_controls_0.obj"),
    ("Cat", 314, 2043.5, 3.20 + 0.25, "fab3dwire_horse_bull_controls_1.obj"),
    ("Dolphin", 339, 2253.5, 4.43 + 0.27, "fab3dwire_skull_wineglass_controls.obj"),
    ("Leaf", 345, 3429.8, 3.03 + 0.24, "fab3dwire_guitar_coffee_controls.obj"),
    ("Ma", 157, 3304.2, 0.95 + 0.09, "repulsive_nice_trefoil.obj"),
    ("Motorbike", 384, 4488.8, 2.55 + 0.29, "repulsive_sampleknot.obj"),
    ("Woman", 329, 2064.5, 2.83 + 0.25, "repulsive_squiggle-on-sphere.obj"),
]


# ------------------------------------------------------------ drawings

def sampled_path(pieces, step=1.0):
    """Points every ``step`` mm along (kind, ...) pieces: ("line", length) or
    ("arc", radius, turn in deg, +1 left / -1 right), from the origin heading +x."""
    position, heading, points = np.zeros(2), 0.0, [np.zeros(2)]
    for piece in pieces:
        length = piece[1] if piece[0] == "line" else piece[1] * math.radians(piece[2])
        count = max(1, int(round(length / step)))
        for _ in range(count):
            if piece[0] == "line":
                position = position + length / count * np.array([math.cos(heading), math.sin(heading)])
            else:
                turn = piece[3] * math.radians(piece[2]) / count
                chord = 2 * piece[1] * math.sin(abs(turn) / 2)
                position = position + chord * np.array([math.cos(heading + turn / 2),
                                                        math.sin(heading + turn / 2)])
                heading += turn
            points.append(position)
    return np.column_stack([np.array(points), np.zeros(len(points))])


def rounded_rectangle():
    """330 x 240 mm, corners of radius 40: 1,071 mm of lines and quarter circles."""
    sides = [("line", 250.0), ("arc", 40.0, 90, 1), ("line", 160.0), ("arc", 40.0, 90, 1)] * 2
    return wire_io.Wire(sampled_path(sides)[:-1], True, "rounded rectangle")


def serpentine(periods):
    """Lines of 100 mm joined by half circles of radius 30 mm, left and right."""
    pieces = []
    for k in range(periods):
        pieces += [("line", 100.0), ("arc", 30.0, 180, 1 if k % 2 == 0 else -1)]
    return wire_io.Wire(sampled_path(pieces + [("line", 100.0)]), False, "serpentine %d" % periods)


def spiral(step=1.0):
    """Archimedean spiral, radius 40 to 120 mm over two turns, every ``step`` mm."""
    theta = np.linspace(0, 4 * math.pi, 20000)
    radius = 40 + 80 * theta / (4 * math.pi)
    return _resampled_curve(np.column_stack([radius * np.cos(theta), radius * np.sin(theta)]),
                            False, step, "spiral")


def epitrochoid(step=1.0):
    """x = 6 cos t - 3.6 cos 6t, y = 6 sin t - 3.6 sin 6t, times 20 mm: five inner loops."""
    t = np.linspace(0, 2 * math.pi, 20000)[:-1]
    curve = 20 * np.column_stack([6 * np.cos(t) - 3.6 * np.cos(6 * t), 6 * np.sin(t) - 3.6 * np.sin(6 * t)])
    return _resampled_curve(curve, True, step, "epitrochoid")


def half_ellipse(count):
    """Half an ellipse of axes 100 and 50 mm, ``count`` points evenly in its parameter."""
    t = np.linspace(0.0, math.pi, count)
    return wire_io.Wire(np.column_stack([100 * np.cos(t), 50 * np.sin(t), np.zeros(count)]), False,
                        "half ellipse %d" % count)


def leaf(scale):
    """The outline of the shared leaf icon (lucide, 24 units) scaled before the SVG is sampled."""
    wire = wire_io.read_svg(os.path.join(SHARED, "curves", "2d", "lucide", "leaf.svg"), scale=scale)[0]
    wire.name = "leaf x%d" % scale
    return wire


def _resampled_curve(xy, closed, step, name):
    wire = wire_io.Wire(np.column_stack([xy, np.zeros(len(xy))]), closed, name)
    return wire_io.resampled(wire, int(round(wire.length() / step)))


# ------------------------------------------------------------ sweeps

def measured(fit, wire, memory=True, runs=1):
    """(least CPU s of ``runs`` fits, peak MB, result or error), memory from another run."""
    seconds = math.inf
    for _ in range(runs):
        start = time.process_time()
        try:
            result = fit(wire.points, wire.closed, "tuneit-desktop", EPS)
        except WireWBError as exc:
            result = exc
        seconds = min(seconds, time.process_time() - start)
    if not memory:
        return seconds, math.nan, result
    tracemalloc.start()
    try:
        fit(wire.points, wire.closed, "tuneit-desktop", EPS)
    except WireWBError:
        pass
    peak = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    return seconds, peak, result


def sweep(title, wires, baselines):
    """Rows (wire, (s, MB, result) of fit_wire, the same of the fitter of BEFORE or (nan, nan,
    None), of the exact DP or None) of (wire, run the exact DP too, run BEFORE too) triples, all
    in this process."""
    rows = []
    for wire, with_exact, with_previous in wires:
        new = measured(fit_wire, wire, runs=SWEEP_RUNS)
        previous = measured(baselines["previous"], wire, runs=SWEEP_RUNS) if with_previous else \
            (math.nan, math.nan, None)
        old = measured(baselines["exact"], wire) if with_exact else None
        rows.append((wire, new, previous, old))
        print("%-20s %5d pts %5.0f mm  new %5.2f s %4.0f MB %s  before %5.2f s %4.0f MB %s  exact %s"
              % (title, len(wire.points), wire.length(), new[0], new[1], _energy(new[2]), previous[0],
                 previous[1], _energy(previous[2]),
                 "-" if old is None else "%5.2f s %4.0f MB %s" % (old[0], old[1], _energy(old[2]))),
              flush=True)
    return rows


def _energy(result):
    return "-" if result is None else "failed" if isinstance(result, WireWBError) else "%.1f" % result.energy


def _vs(result, other, digits=1):
    if any(r is None or isinstance(r, WireWBError) for r in (result, other)):
        return "-"
    return "%+.*f %%" % (digits, 100 * (result.energy / other.energy - 1))


def sweep_lines(title, rows):
    sizes = [len(w.points) for w, _, _, _ in rows]
    exact = [(len(w.points), old[0]) for w, _, _, old in rows if old is not None]
    lines = ["", "### " + title, "",
             "| points | length mm | fit s | fit peak MB | fit energy | segments | before s | "
             "before MB | before energy | speed-up | energy vs before | exact DP s | "
             "exact peak MB | exact energy | energy vs exact |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for wire, new, previous, old in rows:
        segments = "-" if isinstance(new[2], WireWBError) else "%d" % new[2].counts["segments"]
        lines.append("| %d | %.0f | %.2f | %.0f | %s | %s | %s | %s | %s |"
                     % (len(wire.points), wire.length(), new[0], new[1], _energy(new[2]), segments,
                        "- | - | - | -" if previous[2] is None else "%.2f | %.0f | %s | %.1fx" % (
                            previous[0], previous[1], _energy(previous[2]), previous[0] / new[0]),
                        _vs(new[2], previous[2]),
                        "- | - | - | -" if old is None else "%.2f | %.0f | %s | %s"
                        % (old[0], old[1], _energy(old[2]), _vs(new[2], old[2]))))
    before = [(len(w.points), p[0]) for w, _, p, _ in rows if p[2] is not None]
    lines += ["", "Growth exponent of the CPU time: fit %.2f (%d to %d points), before %s%s; peak "
              "memory %.0f to %.0f MB." % (
                  exponent(sizes, [n[0] for _, n, _, _ in rows]), sizes[0], sizes[-1],
                  "%.2f (%d to %d points)" % (exponent(*zip(*before)), before[0][0], before[-1][0])
                  if len(before) > 1 else "-",
                  ", exact DP %.2f (%d to %d points)" % (exponent(*zip(*exact)), exact[0][0], exact[-1][0])
                  if len(exact) > 1 else "",
                  min(n[1] for _, n, _, _ in rows), max(n[1] for _, n, _, _ in rows))]
    return lines


def fresh_first_fit(kernel):
    """What one fit costs a fresh process with ``kernel`` ("compiled": numba imported and the
    cached loop loaded; "numpy"): a dict of the first fit's CPU s, the process's CPU s in all
    and its peak resident MB (C libraries included), on the 1,000-point rectangle."""
    if kernel is None:   # the child: run one fit, print the figures
        compiled_candidates.ENABLED = sys.argv[sys.argv.index("--fresh") + 1] == "compiled"
        wire = wire_io.resampled(rounded_rectangle(), 1000)
        start = time.process_time()
        fit_wire(wire.points, wire.closed, "tuneit-desktop", EPS)
        with open("/proc/self/status") as status:   # VmHWM, not ru_maxrss: that keeps the parent's peak
            peak_kb = next(int(line.split()[1]) for line in status if line.startswith("VmHWM:"))
        print(json.dumps({"fit": time.process_time() - start, "process": time.process_time(),
                          "resident": peak_kb / 1024}))
        return None
    out = subprocess.run([sys.executable, os.path.abspath(__file__), "--fresh", kernel], check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.splitlines()[-1])


def fresh_lines():
    figures = {kernel: fresh_first_fit(kernel) for kernel in ("compiled", "numpy")}
    print("fresh process:", figures, flush=True)
    return ["", "A fresh process fitting the 1,000-point rectangle once (its first fit's CPU s, the "
            "process's CPU s in all, peak resident MB): with compiled_candidates %(fit).2f s, %(process).2f s, "
            "%(resident).0f MB; " % figures["compiled"] + "numpy kernel only %(fit).2f s, %(process).2f s, "
            "%(resident).0f MB (numba and LLVM are loaded once per process)." % figures["numpy"]]


def sweeps():
    baselines = {"exact": exact_dp.load(), "previous": exact_dp.load(BEFORE)}
    base = rounded_rectangle()
    density = sweep("rounded rectangle", [(wire_io.resampled(base, n), n in EXACT_DENSITIES, True)
                                          for n in sorted(set(DENSITIES) | set(EXACT_DENSITIES))],
                    baselines)
    curved = sweep("half ellipse", [(half_ellipse(n), False, True) for n in ELLIPSE_POINTS],
                   baselines)
    length = sweep("serpentine", [(serpentine(k), k in EXACT_PERIODS, True) for k in PERIODS], baselines)
    others = sweep("drawings at 1 mm", [(w, True, True) for w in (spiral(), epitrochoid())], baselines)
    scaled = sweep("leaf scaled", [(leaf(scale), scale <= SCALES[1], True) for scale in SCALES],
                   baselines)
    return baselines["exact"], (sweep_lines("Density: the 1,071 mm rounded rectangle resampled", density)
            + sweep_lines("Density, curved: a half ellipse of axes 100 and 50 mm (242 mm) sampled %d to "
                          "%d times" % (ELLIPSE_POINTS[0], ELLIPSE_POINTS[-1]),
                          curved)
            + sweep_lines("Length: a serpentine of 2 to 16 periods (100 mm lines, r 30 mm half "
                          "circles) sampled every 1 mm", length)
            + sweep_lines("Drawings sampled every 1 mm (spiral, epitrochoid)", others)[:-2]
            + sweep_lines("Scale: the outline of lucide's leaf.svg (shared) scaled %d to %d times (0.56 to "
                          "8.9 m) as `--scale` reads it, a sample every 2 mm"
                          % (SCALES[0], SCALES[-1]), scaled)
            + fresh_lines())


def best_of(function, repeats=REPEATS):
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        try:
            result = function()
        except WireWBError as exc:
            result = exc
        times.append(time.perf_counter() - start)
    return min(times), result


def describe(result):
    if isinstance(result, WireWBError):
        return {"ok": False, "message": str(result)}
    return {"ok": True, "counts": result.counts, "mean": result.mean_error, "max": result.max_error,
            "energy": result.energy, "problems": len(result.problems),
            "stages": "%.2f / %.2f" % (result.timings["candidates"], result.timings["selection"])}


def row_wire(count, length, curve):
    """The shared curve resampled to the row's point count and scaled to its length (capped)."""
    wire = wire_io.read_wires(os.path.join(SHARED, "curves", "3d", curve))[0]
    target = min(length, MAX_LENGTH_MM)
    return wire_io.resampled(wire_io.scaled(wire, target / wire.length()), count)


def unpruned_fit(*args):
    """fit_wire with every line direction a start tangent, every line one that may start arcs
    (segmentation.ALONG_RUNS off) and, after a stuck L_min / 2 level, every point a break
    (segmentation.FROM_STUCK off): on the rows (no denser than the breaks,
    so one DP on every vertex) the exact DP under today's machine rules (pin distance after
    arcs, springback), which the old exact DP of exact_dp.COMMIT did not have."""
    names = ("MAX_TANGENTS", "MERGE_DEG", "FROM_STUCK", "ALONG_RUNS")
    kept = [getattr(segmentation, name) for name in names]
    for name, value in zip(names, (10 ** 6, 0.0, False, False)):
        setattr(segmentation, name, value)
    try:
        return fit_wire(*args)
    finally:
        for name, value in zip(names, kept):
            setattr(segmentation, name, value)


def interleaved(fits, wire, runs=ROW_RUNS):
    """(least CPU s, result) of each fit, the fits run in turn ``runs`` times (the load of the
    shared machine changes from second to second: the least is the time it takes)."""
    best = [(math.inf, None)] * len(fits)
    for _ in range(runs):
        for index, fit in enumerate(fits):
            seconds, _, result = measured(fit, wire, memory=False)
            best[index] = min(best[index], (seconds, result), key=lambda pair: pair[0])
    return best


def rows_cpu(names=()):
    """The Table 1 rows in CPU seconds: fit_wire and the fitter of BEFORE in turn, least of
    ROW_RUNS runs each, the exact DP and the unpruned DP in this process, one run each, and
    fit_wire's peak traced memory (another run)."""
    load = os.getloadavg()[0]
    before, exact = exact_dp.load(BEFORE), exact_dp.load()
    rows, totals = [], []
    for model, count, length, paper_seconds, curve in ROWS:
        if names and model not in names:
            continue
        wire = wire_io.Wire(row_wire(count, length, curve).points, True, model)   # closed, as in main
        (new_s, new), (old_s, old) = interleaved((fit_wire, before), wire)
        peak = measured(fit_wire, wire)[1]
        (ref_s, _, ref), (rules_s, _, rules) = (measured(fit, wire, memory=False) for fit in (exact, unpruned_fit))
        rows.append("| %s | %d | %d | %.2f | %.0f | %.2f | %.2fx | %.2f | %.1fx | %.1fx | %.2f | %s | %s | %s "
                    "| %s | %s | %.2f | %s | %s |" % (
                        model, count, len(subdivided(wire.points, True, new.max_edge)), new_s, peak, old_s,
                        old_s / new_s, paper_seconds, paper_seconds / new_s, paper_seconds / old_s, ref_s,
                        _energy(new), _energy(old), _energy(ref), _vs(new, ref, 2), _vs(old, ref, 2),
                        rules_s, _energy(rules), _vs(new, rules, 2)))
        totals.append((new_s, old_s, paper_seconds, 100 * (new.energy / ref.energy - 1),
                       100 * (new.energy / rules.energy - 1)))
        print(rows[-1], flush=True)
    new_s, old_s, paper_s, energy, pruning = (np.array(c) for c in zip(*totals))
    return [ROWS_TITLE, "",
            "CPU seconds (time.process_time) of one `fit_wire` call on each row's input (as in the "
            "first table), against the fitter of commit %s (main before this change), least of %d "
            "runs of the two in turn, and the exact DP (commit %s) and the unpruned DP, one run each, "
            "all in one process; *speed-up* = paper's Fit + GR / CPU s; energy against the exact DP's; "
            "load average %.1f at the start, %.1f at the end, %s, Python %s."
            % (BEFORE, ROW_RUNS, exact_dp.COMMIT, load, os.getloadavg()[0], platform.machine(),
               platform.python_version()), "",
            "| row | points | measured on | CPU s | peak MB | before s | vs before | paper s | speed-up | "
            "before speed-up | exact DP s | energy | before energy | exact energy | vs exact | "
            "before vs exact | unpruned s | unpruned energy | vs unpruned |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"] + rows + [
            "", "Mean CPU %.2f s against %.2f s before (%.2fx) and the paper's %.2f s: speed-up %.1fx-%.1fx "
            "(mean of the times %.1fx); energy against the exact DP %+.2f %% to %+.2f %% (the machine "
            "rules it lacked included), against the unpruned DP under the same rules %+.2f %% to %+.2f %%." % (
                new_s.mean(), old_s.mean(), old_s.mean() / new_s.mean(), paper_s.mean(),
                (paper_s / new_s).min(), (paper_s / new_s).max(), paper_s.mean() / new_s.mean(),
                energy.min(), energy.max(), pruning.min(), pruning.max())]


def rows_section(text):
    """The ROWS_TITLE section of a results text ([] if none)."""
    if ROWS_TITLE not in text:
        return []
    section = text[text.index(ROWS_TITLE):].split("\n")
    ends = [i for i, line in enumerate(section[1:], 1) if line.startswith("## ")]
    return section[:ends[0] if ends else len(section)]


def write_rows(lines):
    """Put the ROWS_TITLE section into RESULTS (replacing the last one), before the sweeps."""
    text = open(RESULTS, encoding="utf-8").read() if os.path.isfile(RESULTS) else ""
    old = rows_section(text)
    if old:
        text = text.replace("\n".join(old).rstrip("\n") + "\n", "")
    sweeps_at = text.find("## Density and length sweeps")
    block = "\n".join(lines) + "\n\n"
    text = text[:sweeps_at] + block + text[sweeps_at:] if sweeps_at >= 0 else text + "\n" + block
    with open(RESULTS, "w", encoding="utf-8") as handle:
        handle.write(text)
    print("results -> %s" % RESULTS)


def main():
    if "--fresh" in sys.argv:
        fresh_first_fit(None)
        return
    compiled_candidates.available()   # numba loaded before any timing (fresh_lines measures what that costs)
    if "--rows" in sys.argv:
        write_rows(rows_cpu(sys.argv[sys.argv.index("--rows") + 1:]))
        return
    load = os.getloadavg()[0]
    exact_fit, sweep_text = sweeps()
    rows = []
    for model, count, length, paper_seconds, curve in ROWS:
        path = os.path.join(SHARED, "curves", "3d", curve)
        if not os.path.isfile(path):
            print("skipped %s: %s not found" % (model, path))
            continue
        target = min(length, MAX_LENGTH_MM)
        wire = row_wire(count, length, curve)
        dp_time, dp = best_of(lambda: fit_wire(wire.points, True, "tuneit-desktop", EPS, "dp"))
        # the baseline selects among the same break points as the DP did
        max_edge = None if isinstance(dp, WireWBError) else dp.max_edge
        base_time, base = best_of(lambda: fit_wire(wire.points, True, "tuneit-desktop", EPS,
                                                   "baseline", max_edge=max_edge))
        exact_time, exact = best_of(lambda: exact_fit(wire.points, True, "tuneit-desktop", EPS, "dp"))
        dense = len(subdivided(wire.points, True, max_edge or 3.5))
        row = {"model": model, "curve": curve, "points": count, "dense": dense, "length": target,
               "paper": paper_seconds, "dp_time": dp_time, "base_time": base_time,
               "dp": describe(dp), "base": describe(base), "exact_time": exact_time,
               "exact": describe(exact)}
        rows.append(row)
        print("%-9s %-40s %3d pts (%4d after split) %6.0f mm  DP %.2f s  exact DP %.2f s  "
              "baseline %.2f s  paper %.2f s"
              % (model, curve, count, dense, target, dp_time, exact_time, base_time, paper_seconds))
        for key in ("dp", "exact", "base"):
            info = row[key]
            print("    %-8s %s" % (key, info if not info["ok"] else
                                   "%(counts)s mean %(mean).3f max %(max).3f energy %(energy).0f "
                                   "broken constraints %(problems)d" % info))
    write_results(rows, load, sweep_text)


def write_results(rows, load, sweep_text=()):
    lines = [
        "# Fitting wires with fabricable lines and arcs (Tune-It section 4)",
        "",
        "What: `fit_wire` (WireWorkbench/tuneit/fitting.py), the DP over break points with the",
        "fabrication constraints inside (`dp`; on dense input breaks chosen on thinned polylines and",
        "refined level by level around the joints, errors on every input point; at most 12 start",
        "tangents per break), against the exact DP it replaced (*exact DP*:",
        "every vertex a break, every line direction a start tangent; bench/exact_dp.py runs it from",
        "git) and the paper's two-step method (`baseline`: eq. (1) labeling without constraints,",
        "then refitting), all run in the same process.",
        "",
        "Input: eight shared 3D curves (`../shared/data/curves/3d`), each resampled to the point",
        "count and scaled to the length of one row of Tune-It Table 1 (lengths capped at 3.5 m),",
        "closed; Tune-It desktop machine (L_min 7 mm, R_min 20 mm, L_in 2 mm, alpha_max 110 deg),",
        "epsilon %.1f mm. Edges longer than L_min/2 are split before fitting, L_min/4 where the DP" % EPS,
        "finds no chain at L_min/2 (column *split*: the points both methods select among).",
        "",
        "How measured: time.perf_counter around the whole `fit_wire` call (checks, candidates,",
        "selection, errors, bend program), best of %d, one process, %s, Python %s, %d cores."
        % (REPEATS, platform.machine(), platform.python_version(), os.cpu_count() or 1),
        "Other sessions shared the machine (load average %.1f at the start): expect +-30%%."
        % load,
        "The paper's figure is Fit + GR of the same row of its Table 2 (C++, i7-13700); *DP stages*",
        "is our split of the last run into candidates (the paper's Fit) / selection (its GR).",
        "*speed-up* = paper time / DP time; *DP vs baseline* = baseline time / DP time.",
        "Energy: the eq. (1)-style energy both methods are scored with (lower is better).",
        "",
        "| row | curve | points | split | length mm | DP s | DP stages s | paper s | speed-up | baseline s | "
        "DP vs baseline | DP segments (lines/arcs) | DP mean / max err mm | DP energy | "
        "exact DP s | exact DP energy | DP vs exact energy | "
        "baseline segments | baseline mean / max err mm | baseline energy | baseline broken |",
        "|---|---|---:|---:|---:|---:|---|---:|---:|---:|---:|---|---|---:|---:|---:|---:|---|---|---:|---:|",
    ]
    for row in rows:
        dp, base = row["dp"], row["base"]
        if dp["ok"]:
            dp_cells = ["%d (%d/%d)" % (dp["counts"]["segments"], dp["counts"]["lines"], dp["counts"]["arcs"]),
                        "%.3f / %.3f" % (dp["mean"], dp["max"]), "%.0f" % dp["energy"]]
        else:
            dp_cells = ["infeasible: " + dp["message"].split(": ", 1)[0], "-", "-"]
        exact = row["exact"]
        dp_cells += ["%.2f" % row["exact_time"], "%.0f" % exact["energy"] if exact["ok"] else "failed",
                     "%+.2f %%" % (100 * (dp["energy"] / exact["energy"] - 1))
                     if exact["ok"] and dp["ok"] else "-"]
        if base["ok"]:
            base_cells = ["%d (%d/%d)" % (base["counts"]["segments"], base["counts"]["lines"],
                                         base["counts"]["arcs"]),
                          "%.3f / %.3f" % (base["mean"], base["max"]), "%.0f" % base["energy"],
                          "%d" % base["problems"]]
        else:
            base_cells = ["error", "-", "-", "-"]
        lines.append("| %s | %s | %d | %d | %.0f | %.2f | %s | %.2f | %.1fx | %.2f | %.1fx | %s | %s |"
                     % (row["model"], row["curve"], row["points"], row["dense"], row["length"],
                        row["dp_time"], dp.get("stages", "-"), row["paper"], row["paper"] / row["dp_time"], row["base_time"],
                        row["base_time"] / row["dp_time"], " | ".join(dp_cells), " | ".join(base_cells)))
    fitted = [r for r in rows if r["dp"]["ok"]]
    if fitted:
        lines += ["",
                  "Over the %d fitted rows: DP mean time %.2f s (paper's Fit + GR mean %.2f s on the "
                  "same rows), baseline mean %.2f s; DP mean fitting error %.3f mm (paper Table 1: "
                  "0.387 mm); DP energy below the baseline's on %d of %d; baseline leaves constraints "
                  "broken on %d of %d."
                  % (len(fitted), np.mean([r["dp_time"] for r in fitted]),
                     np.mean([r["paper"] for r in fitted]),
                     np.mean([r["base_time"] for r in fitted]),
                     np.mean([r["dp"]["mean"] for r in fitted]),
                     sum(1 for r in fitted if r["base"]["ok"] and r["dp"]["energy"] <= r["base"]["energy"]),
                     len(fitted),
                     sum(1 for r in fitted if r["base"]["ok"] and r["base"]["problems"]), len(fitted))]
    for row in rows:
        if not row["dp"]["ok"]:
            lines += ["", "%s (%s): the DP reports %s" % (row["model"], row["curve"], row["dp"]["message"])]
    both = [r for r in fitted if r["exact"]["ok"]]
    if both:
        lines += ["", "Against the exact DP on the %d rows both fit: energy %+.2f %% to %+.2f %%, mean "
                  "time %.2f s against %.2f s." % (
                      len(both), min(100 * (r["dp"]["energy"] / r["exact"]["energy"] - 1) for r in both),
                      max(100 * (r["dp"]["energy"] / r["exact"]["energy"] - 1) for r in both),
                      np.mean([r["dp_time"] for r in both]), np.mean([r["exact_time"] for r in both]))]
    if sweep_text:
        lines += ["", "## Density and length sweeps (issue 12)", "",
                  "CPU seconds (time.process_time) of one `fit_wire` call (the least of %d), peak traced"
                  % SWEEP_RUNS,
                  "memory (tracemalloc, another run), the same for the fitter of commit %s (main before"
                  % BEFORE,
                  "this change) and the exact DP (one run) in the same process; load average %.1f at the"
                  % load, "start;",
                  "closed drawings but the serpentine and the spiral; Tune-It desktop, epsilon %.1f mm."
                  % EPS] + list(sweep_text)
    if os.path.isfile(RESULTS):   # the rows in CPU seconds, from the last --rows run
        kept = rows_section(open(RESULTS, encoding="utf-8").read())
        if kept:
            lines += [""] + kept
    with open(RESULTS, "w", encoding="utf-8") as handle:
        handle.write("\n".join(lines) + "\n")
    print("results -> %s" % RESULTS)


if __name__ == "__main__":
    main()
