"""Benchmark: fitting wires with fabricable lines and arcs (Tune-It section 4).

Inputs of the paper's sizes: eight shared 3D curves, each resampled to the
point count and scaled to the length of one row of Tune-It's Table 1 (157 to
384 points; lengths capped at 3.5 m as the issue asks).  Each is fitted by the
exact DP (wirewb's method) and by the paper's two-step baseline in the same
process, best of three runs each (time.perf_counter around fit_wire).  The
DP's time is set against the paper's Fit + GR of the same row of Table 2
(C++ on an i7-13700; ours is Python and numpy on this machine).

Run: PYTHONPATH=. /usr/bin/python3 bench/fitting.py  (writes bench/RESULTS-fitting.md)
"""
import os
import platform
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from WireWorkbench.errors import WireWBError  # noqa: E402
from WireWorkbench.geometry import wire_io  # noqa: E402
from WireWorkbench.tuneit.fitting import fit_wire, subdivided  # noqa: E402

SHARED = os.environ.get("WIREWB_SHARED_DATA", os.path.join(os.path.dirname(ROOT), "shared", "data"))
EPS = 0.6
REPEATS = 3
MAX_LENGTH_MM = 3500.0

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


def main():
    load = os.getloadavg()[0]
    rows = []
    for model, count, length, paper_seconds, curve in ROWS:
        path = os.path.join(SHARED, "curves", "3d", curve)
        if not os.path.isfile(path):
            print("skipped %s: %s not found" % (model, path))
            continue
        wire = wire_io.read_wires(path)[0]
        target = min(length, MAX_LENGTH_MM)
        wire = wire_io.resampled(wire_io.scaled(wire, target / wire.length()), count)
        dp_time, dp = best_of(lambda: fit_wire(wire.points, True, "tuneit-desktop", EPS, "dp"))
        # the baseline selects among the same break points as the DP did
        max_edge = None if isinstance(dp, WireWBError) else dp.max_edge
        base_time, base = best_of(lambda: fit_wire(wire.points, True, "tuneit-desktop", EPS,
                                                   "baseline", max_edge=max_edge))
        dense = len(subdivided(wire.points, True, max_edge or 3.5))
        row = {"model": model, "curve": curve, "points": count, "dense": dense, "length": target,
               "paper": paper_seconds, "dp_time": dp_time, "base_time": base_time,
               "dp": describe(dp), "base": describe(base)}
        rows.append(row)
        print("%-9s %-40s %3d pts (%4d after split) %6.0f mm  DP %.2f s  baseline %.2f s  paper %.2f s"
              % (model, curve, count, dense, target, dp_time, base_time, paper_seconds))
        for key in ("dp", "base"):
            info = row[key]
            print("    %-8s %s" % (key, info if not info["ok"] else
                                   "%(counts)s mean %(mean).3f max %(max).3f energy %(energy).0f "
                                   "broken constraints %(problems)d" % info))
    write_results(rows, load)


def write_results(rows, load):
    lines = [
        "# Fitting wires with fabricable lines and arcs (Tune-It section 4)",
        "",
        "What: `fit_wire` (WireWorkbench/tuneit/fitting.py), exact DP over break points with the",
        "fabrication constraints inside (`dp`), against the paper's two-step method (`baseline`:",
        "eq. (1) labeling without constraints, then refitting) run in the same process.",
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
        "baseline segments | baseline mean / max err mm | baseline energy | baseline broken |",
        "|---|---|---:|---:|---:|---:|---|---:|---:|---:|---:|---|---|---:|---|---|---:|---:|",
    ]
    for row in rows:
        dp, base = row["dp"], row["base"]
        if dp["ok"]:
            dp_cells = ["%d (%d/%d)" % (dp["counts"]["segments"], dp["counts"]["lines"], dp["counts"]["arcs"]),
                        "%.3f / %.3f" % (dp["mean"], dp["max"]), "%.0f" % dp["energy"]]
        else:
            dp_cells = ["infeasible: " + dp["message"].split(": ", 1)[0], "-", "-"]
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
    path = os.path.join(ROOT, "bench", "RESULTS-fitting.md")
    with open(path, "w", encoding="utf-8") as handle:
        handle.write("\n".join(lines) + "\n")
    print("results -> %s" % path)


if __name__ == "__main__":
    main()
