"""Benchmark: target shapes, preload and rest shapes (Miguel et al. 2016, 4.3-4.4) at Table 2's sizes.

Inputs: plane sections of an ellipsoid (axes 120 x 90 x 150 scaled so that the
longest contour is the paper's l_max: Teddy 125.4 cm, Duck 80.1, Airplane
209.5, Car 117.5, Chair 133.1), with the wire and crossing counts of Table 2
(Teddy 4/10, Duck 5/14, Airplane 6/18, Car 6/22, Chair 8/38), 192 points per
input contour, steel-3mm, the DIWire-like profile (l_min 15 mm), t_max 60 %.

1. Per model, processor seconds (time.process_time: the machine is shared) of
   the whole wires stage and of its stages against the paper's times (Knitro,
   3.8 GHz, one thread): target shapes against its S.Opt.; eq. (6)'s optimum
   plus the rest shapes (what the paper computes there) against its R.Conf.;
   apart, the stages the paper does not have: the choice among eq. (6)'s
   near-optimal preloads of the one that holds the most weight (gravity) and
   the verdict (the steps' rigid test on the target shapes, gravity factor,
   margin); the verdict, gravity factor (also at t_max 100 %) and margin; peak
   Python memory (tracemalloc, in the t_max 100 % run, which is not timed) and
   the peak resident memory the stage adds, C libraries included (HiGHS' LPs:
   bench/memory.py, a run in a fresh interpreter).
2. Baseline in the same process, same inputs: the wires stage as it was at the start
   of this session (bench/wires_before.py loads it from git), and how far its answers
   are from the new ones (gravity factor, preload objective, rest shapes).
3. Growth: least-squares exponent of seconds against the free 2D points of the
   target shapes, for both.
4. Density: one model (DENSITY_MODEL) with the wires' point spacing (the target
   shapes' initial spacing, at least l_min) at DENSITY_SPACINGS; per spacing the
   free DOF, the stages' processor seconds, the gravity factor and peak Python
   memory (a separate run under tracemalloc); the exponent of the whole stage's
   seconds against the free DOF.

Run: PYTHONPATH=. /usr/bin/python3 bench/planar.py  (writes bench/RESULTS-planar.md)
"""
import os
import platform
import sys
import time
import tracemalloc
from contextlib import contextmanager

import numpy as np

import wires_before
from growth import exponent
from memory import FLAG, report_growth, resident_growth_mb

from WireWorkbench.planar import layering, made_wires as wires
from WireWorkbench.planar.generate import TABLE2_SIZES, table2_at_length
from WireWorkbench.profiles import load_machine, load_material

PAPER = {"Duck": (80.1, 2.21, 7.54), "Teddy": (125.4, 7.99, 0.02), "Airplane": (209.5, 50.91, 5.86),
         "Car": (117.5, 10.04, 16.12), "Chair": (133.1, 11.47, 95.76)}   # l_max cm, S.Opt. s, R.Conf. s
ORDER = ["Teddy", "Duck", "Airplane", "Car", "Chair"]
SAMPLES = 192
DENSITY_MODEL = "Car"
DENSITY_SPACINGS = (37.5, 25.0, 18.75, 15.0)      # mm; 18.75 = the default (1.25 l_min)
STEEL, DIWIRE = load_material("steel-3mm"), load_machine("diwire")


class ProcessClock:
    """Stands for the time module in made_wires, so its stage timings are processor seconds."""
    perf_counter = staticmethod(time.process_time)


@contextmanager
def process_clock(module):
    """The module's stage timings in processor seconds while inside."""
    clock, module.time = module.time, ProcessClock
    try:
        yield
    finally:
        module.time = clock


def model_structure(name):
    return table2_at_length(*TABLE2_SIZES[name], PAPER[name][0] * 10.0, SAMPLES)


def timed(build, structure, layered, mu, window, fraction=0.6, spacing=None):
    """(result or error text, processor seconds)."""
    start = time.process_time()
    try:
        result = build(structure, layered, STEEL, DIWIRE, mu, window, fraction, spacing=spacing)
    except Exception as exc:      # the baseline may fail where the new stage does not
        return str(exc), time.process_time() - start
    return result, time.process_time() - start


def run_model(name, before):
    structure = model_structure(name)
    layered, mu, window = layering.solve_for_material(structure, STEEL)
    if not layered.stable:
        return {"name": name, "error": "layering found no stable order"}
    with process_clock(wires):
        result, cpu = timed(wires.build_wires, structure, layered, mu, window)
    tracemalloc.start()        # apart: tracemalloc slows Python code two to three times
    full, _ = timed(wires.build_wires, structure, layered, mu, window, 1.0)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    resident = resident_growth_mb(__file__, name)
    old_resident = resident_growth_mb(__file__, name, "", "before")
    with process_clock(sys.modules[before.__module__]):
        old, old_cpu = timed(before, structure, layered, mu, window)
    free = free_dof(result)
    same = not isinstance(old, str) and sorted(old.rests) == sorted(result.rests) and all(
        old.rests[c].rest.shape == result.rests[c].rest.shape for c in result.rests)
    return {"name": name, "P": len(structure.contours), "C": len(structure.crossings), "free": free,
            "shape": result.timings["shape"], "reconf": result.timings["forces"] + result.timings["rest"],
            "holding": result.timings["gravity"], "capacity": result.timings["capacity"], "cpu": cpu,
            "old_cpu": old_cpu, "stable": result.stable,
            "old_shape": old.timings["shape"] if not isinstance(old, str) else float("nan"),
            "gravity": max(0.0, result.capacity.gravity_factor), "margin": result.capacity.margin,
            "gravity_full": max(0.0, full.capacity.gravity_factor),
            "old_gravity": max(0.0, old.capacity.gravity_factor) if not isinstance(old, str) else float("nan"),
            "held": result.capacity.worst_held_wire, "inactive": len(result.inactivated), "peak_mb": peak / 1e6,
            "resident_mb": resident, "old_resident_mb": old_resident,
            "objective_change": abs(result.force.objective - old.force.objective) if same else float("nan"),
            "rest_change": max((float(np.abs(old.rests[c].rest - result.rests[c].rest).max())
                                for c in result.rests if c not in result.repairs), default=0.0)
            if same else float("nan"), "repaired": sorted(result.repairs)}


def growth(rows, key):
    """Growth exponent of rows' `key` against their free DOF (memory under 1 MB counts as 1 MB:
    the log of a growth near zero would rule the slope)."""
    return exponent([r["free"] for r in rows], [max(r[key], 1.0) if key == "resident_mb" else r[key] for r in rows])


def free_dof(result):
    return sum(int((~s.fixed).sum()) * 2 for s in result.shapes.values())


def density_rows(name=DENSITY_MODEL, spacings=DENSITY_SPACINGS):
    """Per spacing: the whole stage (process clock stage timings) and its peak memory."""
    structure = model_structure(name)
    layered, mu, window = layering.solve_for_material(structure, STEEL)
    rows = []
    for spacing in spacings:
        with process_clock(wires):
            result, cpu = timed(wires.build_wires, structure, layered, mu, window, spacing=spacing)
        tracemalloc.start()
        timed(wires.build_wires, structure, layered, mu, window, spacing=spacing)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        if isinstance(result, str):
            rows.append({"spacing": spacing, "error": result})
            continue
        resident = resident_growth_mb(__file__, name, spacing)
        rows.append({"spacing": spacing, "free": free_dof(result), "shape": result.timings["shape"],
                     "reconf": result.timings["forces"] + result.timings["rest"],
                     "holding": result.timings["gravity"], "cpu": cpu,
                     "gravity": max(0.0, result.capacity.gravity_factor), "inactive": len(result.inactivated),
                     "peak_mb": peak / 1e6, "resident_mb": resident})
    return rows


def density_lines(rows, name=DENSITY_MODEL):
    lines = ["", "Density: %s with the wires' point spacing varied (input contours %d points each; "
             "processor seconds; peak memory from a separate run under tracemalloc; resident: the stage's peak "
             "resident growth, C libraries included, in a fresh interpreter)." % (name, SAMPLES), "",
             "| spacing mm | free DOF | S.Opt. here s | eq. (6)+rest s | gravity s | whole stage s | gravity factor "
             "| inactive crossings | peak MB | resident MB |", "|---|---|---|---|---|---|---|---|---|---|"]
    ok = [r for r in rows if "error" not in r]
    for r in rows:
        if "error" in r:
            lines.append("| %.2f | %s |" % (r["spacing"], r["error"]))
            continue
        lines.append("| %.2f | %d | %.2f | %.2f | %.2f | %.2f | %.4f | %d | %.1f | %.0f |" % (
            r["spacing"], r["free"], r["shape"], r["reconf"], r["holding"], r["cpu"], r["gravity"], r["inactive"],
            r["peak_mb"], r["resident_mb"]))
    if len(ok) >= 2:
        lines += ["", "Density growth exponent (whole stage's seconds against free DOF): %.2f; "
                  "target shapes alone %.2f; resident memory %.2f." % (
                      growth(ok, "cpu"), growth(ok, "shape"), growth(ok, "resident_mb"))]
    return lines


def main():
    before = wires_before.load()
    load_at_start = os.getloadavg()
    rows = [run_model(name, before) for name in ORDER]
    lines = ["# Benchmark: target shapes, preload, rest shapes (Miguel 2016, 4.3-4.4)", "",
             "Machine: %s, Python %s; one process, one thread; load average %s when it started, %s when "
             "it ended." % (platform.processor() or platform.machine(), platform.python_version(),
                            " ".join("%.1f" % v for v in load_at_start),
                            " ".join("%.1f" % v for v in os.getloadavg())), "",
             "Processor seconds (time.process_time). Before: the wires stage at the start of session 6 "
             "(7187821, bench/wires_before.py), same process, same inputs; |change|: how far its answers "
             "are from the new ones. eq. (6)+rest: eq. (6)'s optimum and the rest shapes, the paper's "
             "R.Conf.; gravity: the choice among its near-optimal preloads of the one that holds the most "
             "weight; verdict: the steps' rigid test, gravity factor and margin (both not in the paper).", "",
             "| model | P | C | free DOF | S.Opt. here s | before s | paper S.Opt. s | here / paper | eq. (6)+rest s "
             "| paper R.Conf. s | here / paper | gravity s | verdict s | whole stage s | whole / paper S.Opt.+R.Conf. "
             "| before s | now / before | stable | gravity factor (before) | at t_max 100 % | margin | held wire "
             "| objective |change| N | rest |change| mm (wires not repaired) | repaired (cut moved) | peak MB "
             "| resident MB (before) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    ok = [r for r in rows if "error" not in r]
    for r in rows:
        if "error" in r:
            lines.append("| %s | - | - | - | %s |" % (r["name"], r["error"]))
            continue
        _, shape_paper, reconf_paper = PAPER[r["name"]]
        lines.append("| %s | %d | %d | %d | %.2f | %.2f | %.2f | %.2f | %.3f | %.2f | %.3f | %.2f | %.2f | %.2f "
                     "| %.3f | %.2f | %.2f | %s | %.4f (%.4f) | %.2f | %.3g | %s | %.1e | %.1e | %s | %.1f | %.0f (%.0f) |"
                     % (r["name"], r["P"], r["C"], r["free"], r["shape"], r["old_shape"], shape_paper,
                        r["shape"] / shape_paper, r["reconf"], reconf_paper, r["reconf"] / reconf_paper,
                        r["holding"], r["capacity"], r["cpu"], r["cpu"] / (shape_paper + reconf_paper),
                        r["old_cpu"], r["cpu"] / r["old_cpu"], r["stable"], r["gravity"],
                        r["old_gravity"], r["gravity_full"], r["margin"], r["held"], r["objective_change"],
                        r["rest_change"], ", ".join(map(str, r["repaired"])) or "-", r["peak_mb"], r["resident_mb"],
                        r["old_resident_mb"]))
    if len(ok) >= 2:
        lines += ["", "Growth exponents (log-log least squares against free DOF): the whole stage's seconds "
                  "now %.2f, before %.2f; resident memory %.2f." % (
                      growth(ok, "cpu"), growth(ok, "old_cpu"), growth(ok, "resident_mb"))]
    lines += density_lines(density_rows())
    text = "\n".join(lines) + "\n"
    print(text)
    with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "RESULTS-planar.md"), "w") as out:
        out.write(text)


def resident_run(name, spacing="", version="now"):
    """The wires stage of one model (and spacing; "before": the baseline's) for bench/memory.py's
    fresh interpreter."""
    build = wires_before.load() if version == "before" else wires.build_wires

    def prepare():
        structure = model_structure(name)
        return (structure,) + tuple(layering.solve_for_material(structure, STEEL))
    report_growth(prepare, lambda p: build(p[0], p[1], STEEL, DIWIRE, p[2], p[3], 0.6,
                                           spacing=float(spacing) if spacing else None))


if __name__ == "__main__":
    if sys.argv[1:2] == [FLAG]:
        resident_run(*sys.argv[2:])
    else:
        main()
