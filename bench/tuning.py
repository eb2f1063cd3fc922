"""Benchmark: collision-free machine bending with the fewest tuned points (Tune-It section 5).

Inputs of the paper's sizes: the Quick, Draw! sketches of the shared data
named like Table 1's models (bird, cat, dolphin, leaf, motorbike; horse for
Ma, swan for Bull, teddy-bear for Woman), longest stroke, resampled to the
row's point count #N_p and scaled to its length L_t, fitted (fit_pieces, eps
0.6 mm, aluminium 1.5 mm: split at corners the machine cannot bend, as `wirewb fit` does,
each piece planned and the row's figures summed) on the Tune-It desktop machine, then planned by
plan_machine_bending (score, greedy, beam width 5, omega 0.3, seed 0).

Set against, in the same process:
- the greedy method of 5.1 (tuned points; the beam must not need more);
- a naive simulator: the untuned program played with fixed steps (every
  NAIVE_TURN_DEG of a turn, NAIVE_SLIDE_MM of a slide, points every
  NAIVE_SPACING_MM), the approach without the adaptive space-time bound:
  the ratio of its time to ours for the same full play;
- the paper's Table 2 (Sc + BS + CRO of the row, C++ on an i7-13700) and
  its #N_tp column.
A size sweep on generated inward spirals (n bends of 30 deg, segments from
60 down to 20 mm: every turn closes round the outlet, so tuned points grow
with n; n = 24, 48, 96, up to Table 1's segment counts and 3.8 m) gives the
growth exponent of time in the number of bends and the beam's tuned points
against greedy's; memory is the process's peak resident size after each run
(getrusage).

*Before* is the search as it was at BEFORE_COMMIT (session 3's code: every chord swept,
frames built step by step, feasible ranges one side at a time), loaded from git beside the
current modules and run on the same fitted programs in the same process; its tuned points,
nodes and CRO calls must equal ours.

Run: PYTHONPATH=. /usr/bin/python3 bench/tuning.py  (writes bench/RESULTS-tuning.md)
"""
import math
import os
import platform
import sys
import time
import resource

import numpy as np

import git_modules
from growth import exponent

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from WireWorkbench.errors import WireWBError  # noqa: E402
from WireWorkbench.fabrication.bend_program import BendProgram, Step  # noqa: E402
from WireWorkbench.geometry import wire_io  # noqa: E402
from WireWorkbench.tuneit.fitting import fit_pieces, fit_wire  # noqa: E402
from WireWorkbench.tuneit.machine_model import machine_model  # noqa: E402
from WireWorkbench.tuneit.plan import plan_machine_bending  # noqa: E402
from WireWorkbench.tuneit.simulation import Simulator, to_machine  # noqa: E402
from WireWorkbench.tuneit.tuning import Untunable  # noqa: E402

SHARED = os.environ.get("WIREWB_SHARED_DATA", os.path.join(os.path.dirname(ROOT), "shared", "data"))
MACHINE = "tuneit-desktop"
BEFORE_COMMIT = "c71b726"    # main when session 4 started


def plan_before():
    """plan_machine_bending of BEFORE_COMMIT (its tuneit modules renamed ``_before_*``)."""
    return git_modules.load(BEFORE_COMMIT, "WireWorkbench.tuneit",
                            ("machine_model", "simulation", "tuning", "plan"), "_before_").plan_machine_bending


def search_cpu(plan_function, program):
    """(score + search CPU s, plan) of one planning run; an Untunable's plan when it fails."""
    try:
        plan = plan_function(program, MACHINE, seed=0)
    except Exception as exc:            # each version's own Untunable
        if not hasattr(exc, "plan"):
            raise
        plan = exc.plan
    return plan.timings["cpu"]["score"] + plan.timings["cpu"]["search"], plan


def answer(plan):
    return ([(p["bend"], round(p["machine_angle"], 9)) for p in plan.tuned_points],
            plan.search["nodes"], plan.search["cro_calls"], plan.search["greedy_tuned"])
NAIVE_TURN_DEG, NAIVE_SLIDE_MM, NAIVE_SPACING_MM = 0.5, 0.5, 0.5

# Table 1/2 row: (points, length mm, segments, paper Sc + BS + CRO s, paper Algo s, #N_tp, sketch)
ROWS = [
    ("Bird", 340, 2473.5, 96, 2.53 + 0.58 + 9.52, 17.96, 3, "bird"),
    ("Bull", 313, 3307.8, 107, 0.35 + 0.47 + 42.92, 46.01, 7, "swan"),
    ("Cat", 314, 2043.5, 91, 1.01 + 0.10 + 1.63, 6.19, 3, "cat"),
    ("Dolphin", 339, 2253.5, 107, 5.46 + 0.30 + 4.18, 14.64, 3, "dolphin"),
    ("Leaf", 345, 3429.8, 126, 3.06 + 1.10 + 147.99, 155.42, 9, "leaf"),
    ("Ma", 157, 3304.2, 64, 2.35 + 0.17 + 4.25, 7.81, 4, "horse"),
    ("Motorbike", 384, 4488.8, 118, 4.38 + 3.43 + 303.36, 314.01, 8, "motorbike"),
    ("Woman", 329, 2064.5, 110, 0.55 + 0.16 + 4.76, 8.55, 9, "teddy-bear"),
]


def sketch(name, points, length):
    path = os.path.join(SHARED, "curves", "2d", "quickdraw", name + ".ndjson")
    wire = max(wire_io.read_wires(path), key=lambda w: w.length())
    return wire_io.resampled(wire_io.scaled(wire, length / wire.length()), points)


def spiral(bends):
    """An inward polygonal spiral: every turn encloses the outlet, so it must be tuned."""
    steps = []
    for k in range(bends):
        steps += [Step("feed", length=60.0 - 40.0 * k / bends), Step("bend", angle=30.0)]
    steps += [Step("feed", length=20.0), Step("cut")]
    return BendProgram(steps=steps, diameter=1.5, machine=MACHINE)


def naive_play(program, model):
    """Smallest body clearance over every motion by fixed-step sampling (the baseline)."""
    sim = Simulator(program, model)
    config = sim.configuration(sim.angles())
    layout = sim.layout
    worst = math.inf
    for k, step in enumerate(program.steps):
        before = layout.chords_before[k]
        if before == 0 or step.op == "cut":
            continue
        a, b = sim.made_part(config, k)
        pieces = np.maximum(1, np.ceil(np.linalg.norm(b - a, axis=1) / NAIVE_SPACING_MM)).astype(int)
        points = np.concatenate([a[i] + np.linspace(0, 1, n + 1)[:, None] * (b[i] - a[i])
                                 for i, n in enumerate(pieces)])
        motion = sim.motion(step)
        if motion.axis is None:
            count = int(math.ceil(np.linalg.norm(motion.shift) / NAIVE_SLIDE_MM))
        else:
            count = int(math.ceil(abs(math.degrees(motion.angle)) / NAIVE_TURN_DEG))
        for t in np.linspace(0.0, 1.0, max(count, 1) + 1):
            moved = motion.at(points, np.full(len(points), t))
            worst = min(worst, float(sim.solids.distances(moved).min()) - sim.radius)
    return worst


def plan_row(points, length, sketch_name):
    """The row's sketch fitted as ``wirewb fit`` does (split at corners the machine cannot bend,
    one program per piece), then each piece planned: [(fit, plan, seconds, failure)]."""
    wire = sketch(sketch_name, points, length)
    start = time.perf_counter()
    pieces, _ = fit_pieces(wire.points, wire.closed, MACHINE, 0.6, material="aluminium-1.5mm",
                           diameter=1.5)
    fit_seconds = (time.perf_counter() - start) / len(pieces)
    planned = []
    for _, fit in pieces:
        start = time.perf_counter()
        try:
            plan = plan_machine_bending(fit.program, MACHINE, seed=0, timings={"fit": fit_seconds})
            failure = None
        except Untunable as exc:
            plan, failure = exc.plan, str(exc)
        planned.append((fit, plan, time.perf_counter() - start, failure))
    return planned


def piece_figures(fit, plan, seconds, failure, model, before_plan):
    """The bench's figures of one planned piece (summed over a row's pieces by main)."""
    start = time.perf_counter()
    Simulator(fit.program, model).run()
    ours = time.perf_counter() - start
    start = time.perf_counter()
    naive_play(fit.program, model)
    naive = time.perf_counter() - start
    before_seconds, before = search_cpu(before_plan, fit.program)
    return {"segments": fit.counts["segments"], "bends": plan.search["bends"], "fit_s": plan.timings["fit"],
            "score_s": plan.timings["score"], "search_s": plan.timings["search"],
            "cro_s": plan.timings["cro"], "greedy_s": plan.timings.get("greedy", 0.0),
            "total_s": seconds + plan.timings["fit"],
            "ours_search": plan.timings["cpu"]["score"] + plan.timings["cpu"]["search"],
            "tuned": len(plan.tuned_points) if failure is None else None,
            "greedy": plan.search.get("greedy_tuned"), "nodes": plan.search["nodes"],
            "cro_calls": plan.search["cro_calls"], "collision_free": plan.collision_free,
            "failure": failure, "play_s": ours, "naive_s": naive,
            "before_s": before_seconds, "same_answer": answer(before) == answer(plan)}


def summed(pieces):
    """One row's figures from its pieces' (sums; None where any piece has None; all() of flags)."""
    row = {}
    for key in pieces[0]:
        values = [piece[key] for piece in pieces]
        if key in ("collision_free", "same_answer"):
            row[key] = all(values)
        elif key == "failure":
            row[key] = "; ".join(v for v in values if v) or None
        else:
            row[key] = None if any(v is None for v in values) else sum(values)
    return row


PAPER_MIN_SEGMENTS = 64                 # Table 1's smallest wire
FINER_EPS = (0.3, 0.15)                 # epsilon lowered until a sketch has as many segments


def paper_size_lines():
    """Rows at the paper's segment counts: each sketch refitted at the first of FINER_EPS that
    gives it at least Table 1's 64 segments in one piece (none: left out), then planned; score +
    search CPU against the row's Algo column."""
    lines = ["", "At the paper's sizes (each sketch refitted at epsilon %s, the first that gives at "
             "least %d segments in one piece; score + search CPU s):" % (
                 " then ".join("%g" % e for e in FINER_EPS), PAPER_MIN_SEGMENTS), "",
             "| row | epsilon mm | segments (paper) | bends | ours s | paper Algo s | vs Algo | tuned (greedy) |",
             "|---|---:|---|---:|---:|---:|---:|---|"]
    for model_name, points, length, segments, _, paper_algo, _, name in ROWS:
        wire = sketch(name, points, length)
        for eps in FINER_EPS:
            try:
                fit = fit_wire(wire.points, wire.closed, MACHINE, eps, material="aluminium-1.5mm", diameter=1.5)
            except WireWBError:
                break
            if fit.counts["segments"] >= PAPER_MIN_SEGMENTS:
                seconds, plan = search_cpu(plan_machine_bending, fit.program)
                tuned = "failed" if plan.failure else str(len(plan.tuned_points))
                lines.append("| %s | %g | %d (%d) | %d | %.2f | %.2f | %.1fx | %s (%s) |"
                             % (model_name, eps, fit.counts["segments"], segments, plan.search["bends"],
                                seconds, paper_algo, paper_algo / max(seconds, 1e-9), tuned,
                                plan.search.get("greedy_tuned")))
                print(lines[-1], flush=True)
                break
    return lines


def main():
    model = machine_model(MACHINE)
    load = os.getloadavg()[0]
    before_plan = plan_before()
    lines = []
    rows, skipped = [], []
    for model_name, points, length, segments, paper_search, paper_algo, paper_tp, name in ROWS:
        try:
            planned = plan_row(points, length, name)
        except (WireWBError, OSError) as exc:
            print("%s: skipped: %s" % (model_name, exc))
            skipped.append((model_name, name, str(exc)))
            continue
        row = {"model": model_name, "sketch": name if len(planned) == 1 else "%s, %d pieces" % (name, len(planned)),
               "points": points, "length": length, "paper_segments": segments,
               "paper_search": paper_search, "paper_algo": paper_algo, "paper_tp": paper_tp}
        row.update(summed([piece_figures(*piece, model, before_plan) for piece in planned]))
        rows.append(row)
        print(row, flush=True)
    # size sweep on generated spirals
    sweep = []
    for bends in (24, 48, 96):
        program = spiral(bends)
        seconds, plan = search_cpu(plan_machine_bending, program)
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
        before_seconds, before = search_cpu(before_plan, program)
        sweep.append((bends, program.total_length(), plan.search["greedy_tuned"], seconds, peak,
                      len(plan.tuned_points), plan.search["cro_calls"], before_seconds,
                      answer(before) == answer(plan)))
        print(sweep[-1], flush=True)
    growth = exponent([s[0] for s in sweep], [s[3] for s in sweep])
    growth_before = exponent([s[0] for s in sweep], [s[7] for s in sweep])

    out = ["# Tuned points for collision-free machine bending (Tune-It section 5)", "",
           "What: `plan_machine_bending` (WireWorkbench/tuneit/plan.py): the score stage (L(p)), "
           "the greedy method, the beam search (width 5, omega 0.3, seed 0) over the swept "
           "collision simulator (tuneit/simulation.py), on the Tune-It desktop machine model.", "",
           "Input: the Quick, Draw! sketches of the shared data named like Tune-It Table 1's "
           "models (horse for Ma, swan for Bull, teddy-bear for Woman), longest stroke, "
           "resampled to the row's #N_p and scaled to its L_t, fitted with `fit_pieces` (split at "
           "corners the machine cannot bend, as `wirewb fit` does; a split row's figures are its "
           "pieces' sums) "
           "(epsilon 0.6 mm, aluminium 1.5 mm wire).", "",
           "How measured: CPU time (time.process_time) of the score stage and the beam search "
           "(plan timings[\"cpu\"]; fit, score, search and CRO columns are wall time, "
           "time.perf_counter), one run, one process, x86_64, Python %s, 2 cores "
           "shared with other sessions (load average %.1f at the start). "
           "*ours* = score + search CPU (greedy excluded: it is the baseline); the paper's figure "
           "is Sc + BS + CRO of the same row of Table 2 (C++, i7-13700). *play vs naive*: one "
           "full play of the untuned program by the adaptive simulator against fixed-step "
           "sampling (every %.1f deg / %.1f mm, points every %.1f mm), same process."
           % (platform.python_version(), load, NAIVE_TURN_DEG, NAIVE_SLIDE_MM, NAIVE_SPACING_MM), "",
           "| row | sketch | points | length mm | segments (paper) | bends | fit s | score s | "
           "search s | CRO s | ours s | before s | paper s | speed-up | paper Algo s | vs Algo | "
           "tuned (greedy, paper) | same as before | nodes | CRO calls | collision-free | play s | "
           "naive play s | play vs naive |",
           "|---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|"
           "---:|---:|---|---:|---:|---:|"]
    for r in rows:
        tuned = "failed" if r["tuned"] is None else str(r["tuned"])
        out.append("| %s | %s | %d | %.0f | %d (%d) | %d | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f "
                   "| %.1fx | %.2f | %.1fx | %s (%s, %d) | %s | %d | %d | %s | %.3f | %.2f | %.0fx |"
                   % (r["model"], r["sketch"], r["points"], r["length"], r["segments"],
                      r["paper_segments"], r["bends"], r["fit_s"], r["score_s"], r["search_s"],
                      r["cro_s"], r["ours_search"], r["before_s"], r["paper_search"],
                      r["paper_search"] / max(r["ours_search"], 1e-9), r["paper_algo"],
                      r["paper_algo"] / max(r["ours_search"], 1e-9), tuned, r["greedy"],
                      r["paper_tp"], "yes" if r["same_answer"] else "NO", r["nodes"], r["cro_calls"],
                      r["collision_free"], r["play_s"], r["naive_s"], r["naive_s"] / max(r["play_s"], 1e-9)))
    done = [r for r in rows if r["tuned"] is not None]
    both = [r for r in done if r["greedy"] is not None]
    if rows:
        out += ["", "Over the %d rows: our score + search mean %.2f s (before: %.2f s; paper's Sc + BS + CRO mean "
                "%.2f s on the same rows, its Algo mean %.2f s). Beam tuned points never above "
                "greedy's on %d of %d rows where greedy finished (mean %.1f against %.1f); greedy "
                "found no tuning on %d rows where the beam did. Paper's #N_tp mean on these rows "
                "%.1f (its wires, not ours)."
                % (len(rows), np.mean([r["ours_search"] for r in rows]), np.mean([r["before_s"] for r in rows]),
                   np.mean([r["paper_search"] for r in rows]),
                   np.mean([r["paper_algo"] for r in rows]),
                   sum(1 for r in both if r["tuned"] <= r["greedy"]), len(both),
                   np.mean([r["tuned"] for r in both]) if both else float("nan"),
                   np.mean([r["greedy"] for r in both]) if both else float("nan"),
                   len(done) - len(both), np.mean([r["paper_tp"] for r in rows]))]
    for model_name, name, reason in skipped:
        out += ["", "%s (%s) skipped: the fit failed: %s" % (model_name, name, reason)]
    out += ["", "Size sweep (generated inward spirals, 30 deg bends):", "",
            "| bends | length mm | score + search s | before s | speed-up | beam tuned | greedy tuned | "
            "CRO calls | same as before | process peak RSS MB |",
            "|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|"]
    for bends, length, greedy, secs, mem, tuned, cro, before_secs, same in sweep:
        out.append("| %d | %.0f | %.2f | %.2f | %.1fx | %d | %s | %d | %s | %.1f |"
                   % (bends, length, secs, before_secs, before_secs / max(secs, 1e-9), tuned, greedy, cro,
                      "yes" if same else "NO", mem))
    out += ["", "Growth exponent of score + search CPU time in bends: %.2f (before: %.2f)."
            % (growth, growth_before)] + paper_size_lines() + [""]
    with open(os.path.join(ROOT, "bench", "RESULTS-tuning.md"), "w") as handle:
        handle.write("\n".join(out))
    print("\n".join(out))


if __name__ == "__main__":
    main()
