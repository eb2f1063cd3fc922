"""Benchmark: target shapes, preload and rest shapes (Miguel et al. 2016, 4.3-4.4) at Table 2's sizes.

Inputs: plane sections of an ellipsoid (axes 120 x 90 x 150 scaled so that the
longest contour is the paper's l_max: Teddy 125.4 cm, Duck 80.1, Airplane
209.5, Car 117.5, Chair 133.1), with the wire and crossing counts of Table 2
(Teddy 4/10, Duck 5/14, Airplane 6/18, Car 6/22, Chair 8/38), 192 points per
input contour, steel-3mm, the DIWire-like profile (l_min 15 mm), t_max 60 %.

1. Per model: seconds of the target shapes (the paper's S.Opt.) and of the
   preload plus rest shapes (its R.Conf.), against the paper's times (Knitro,
   3.8 GHz, one thread), the verdict, gravity factor and margin; peak Python
   memory (tracemalloc) of the wires stage.
2. Growth: least-squares exponent of seconds against the optimization size
   (free 2D points of the target shapes; coefficients of the preload).
3. Baseline in the same process (Teddy): the same SLSQP problems with
   central finite-difference gradients instead of the analytic ones.

Run: PYTHONPATH=. /usr/bin/python3 bench/planar.py  (writes bench/RESULTS-planar.md)
"""
import os
import platform
import time
import tracemalloc

import nlopt
import numpy as np

from growth import exponent

from WireWorkbench.planar import forces as forces_of, layering, target_shape, made_wires as wires
from WireWorkbench.planar.generate import TABLE2_SIZES, table2_structure
from WireWorkbench.profiles import load_machine, load_material

PAPER = {"Duck": (80.1, 2.21, 7.54), "Teddy": (125.4, 7.99, 0.02), "Airplane": (209.5, 50.91, 5.86),
         "Car": (117.5, 10.04, 16.12), "Chair": (133.1, 11.47, 95.76)}   # l_max cm, S.Opt. s, R.Conf. s
ORDER = ["Teddy", "Duck", "Airplane", "Car", "Chair"]
SAMPLES = 192
STEEL, DIWIRE = load_material("steel-3mm"), load_machine("diwire")


def model_structure(name):
    wires_count, crossings = TABLE2_SIZES[name]
    base = table2_structure(wires_count, crossings, samples=SAMPLES)
    longest = max(np.linalg.norm(np.roll(c.points, -1, axis=0) - c.points, axis=1).sum() for c in base.contours)
    factor = PAPER[name][0] * 10.0 / longest
    return table2_structure(wires_count, crossings, radii=tuple(factor * r for r in (120.0, 90.0, 150.0)),
                            samples=SAMPLES)


def run_model(name):
    structure = model_structure(name)
    layered, mu, window = layering.solve_for_material(structure, STEEL)
    if not layered.stable:
        return {"name": name, "error": "layering found no stable order"}
    tracemalloc.start()
    start, cpu = time.perf_counter(), time.process_time()
    result = wires.build_wires(structure, layered, STEEL, DIWIRE, mu, window, 0.6)
    total, cpu = time.perf_counter() - start, time.process_time() - cpu
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    free = sum(int((~s.fixed).sum()) * 2 for s in result.shapes.values())
    return {"name": name, "P": len(structure.contours), "C": len(structure.crossings),
            "shape": result.timings["shape"], "forces": result.timings["forces"], "rest": result.timings["rest"],
            "capacity": result.timings["capacity"], "total": total, "cpu": cpu, "free": free,
            "coefficients": len(result.force.coefficients), "stable": result.stable,
            "gravity": max(0.0, result.capacity.gravity_factor), "margin": result.capacity.margin,
            "inactive": len(result.inactivated), "peak_mb": peak / 1e6, "structure": structure,
            "layered": layered, "mu": mu, "window": window, "result": result}


class FiniteDifferences:
    """Replace an nlopt gradient callback by central differences (the naive baseline)."""

    @staticmethod
    def objective(function, step):
        def wrapped(x, grad):
            if grad.size:
                for k in range(len(x)):
                    e = np.zeros_like(x)
                    e[k] = step
                    grad[k] = (function(x + e, np.zeros(0)) - function(x - e, np.zeros(0))) / (2 * step)
            return function(x, np.zeros(0))
        return wrapped

    @staticmethod
    def constraint(function, count, step):
        def wrapped(result, x, grad):
            function(result, x, np.zeros((0, 0)))
            if grad.size:
                plus, minus = np.zeros(count), np.zeros(count)
                for k in range(len(x)):
                    e = np.zeros_like(x)
                    e[k] = step
                    function(plus, x + e, np.zeros((0, 0)))
                    function(minus, x - e, np.zeros((0, 0)))
                    grad[:, k] = (plus - minus) / (2 * step)
        return wrapped


def with_finite_differences(action, step):
    """Run action() with nlopt.opt patched so every gradient is taken by finite differences."""
    original = nlopt.opt

    class Patched:
        def __init__(self, algorithm, n):
            self.inner = original(algorithm, n)

        def set_min_objective(self, f):
            self.inner.set_min_objective(FiniteDifferences.objective(f, step))

        def add_inequality_mconstraint(self, f, tol):
            self.inner.add_inequality_mconstraint(FiniteDifferences.constraint(f, len(tol), step), tol)

        def add_equality_mconstraint(self, f, tol):
            self.inner.add_equality_mconstraint(FiniteDifferences.constraint(f, len(tol), step), tol)

        def __getattr__(self, name):
            return getattr(self.inner, name)

    nlopt.opt = Patched
    try:
        start = time.perf_counter()
        action()
        return time.perf_counter() - start
    finally:
        nlopt.opt = original


def baseline(row):
    """(analytic s, finite-difference s) for one wire's target shape and for the preload."""
    structure, layered, result = row["structure"], row["layered"], row["result"]
    from WireWorkbench.planar import contact
    window_model = contact.contact_model(structure, row["mu"], row["window"])
    problems = wires.wire_problems(structure, window_model, list(result.signs), DIWIRE, row["mu"],
                                   result.max_bend_deg)
    problem = next(iter(problems.values()))
    start = time.perf_counter()
    target_shape.optimize(problem)
    shape_analytic = time.perf_counter() - start
    shape_fd = with_finite_differences(lambda: target_shape.optimize(problem), 1e-6)
    walks = wires.walks_and_cuts(result.target_structure, {})
    order = [result.model.contour_ids.index(c) for c in layered.assembly_order]
    force_problem = forces_of.problem_from(result.model, result.target_signs,
                                           [walks[c][1:3] for c in result.model.contour_ids], order,
                                           result.t_max, 1000.0)
    start = time.perf_counter()
    forces_of.optimize_forces(force_problem)
    forces_analytic = time.perf_counter() - start
    forces_fd = with_finite_differences(lambda: forces_of.optimize_forces(force_problem), 1e-6)
    return shape_analytic, shape_fd, forces_analytic, forces_fd


def main():
    rows = [run_model(name) for name in ORDER]
    lines = ["# Benchmark: target shapes, preload, rest shapes (Miguel 2016, 4.3-4.4)", "",
             "Machine: %s, Python %s; one process, one thread." % (platform.processor() or platform.machine(),
                                                                  platform.python_version()), "",
             "Wall-clock seconds per stage (the machine is shared: see the CPU column, the whole "
             "stage's processor time).", "",
             "| model | P | C | free DOF | S.Opt. here s | paper s | ratio | forces+rest s | paper R.Conf. s "
             "| ratio | capacity s | whole stage wall / CPU s | stable | gravity factor | margin | inactive "
             "| peak MB |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    ok = [r for r in rows if "error" not in r]
    for r in rows:
        if "error" in r:
            lines.append("| %s | - | - | - | %s |" % (r["name"], r["error"]))
            continue
        _, shape_paper, rest_paper = PAPER[r["name"]]
        reconf = r["forces"] + r["rest"]
        lines.append("| %s | %d | %d | %d | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.1f / %.1f | %s | %.2f "
                     "| %.3g | %d | %.1f |"
                     % (r["name"], r["P"], r["C"], r["free"], r["shape"], shape_paper, r["shape"] / shape_paper,
                        reconf, rest_paper, reconf / rest_paper, r["capacity"], r["total"], r["cpu"], r["stable"],
                        r["gravity"], r["margin"], r["inactive"], r["peak_mb"]))
    if len(ok) >= 2:
        lines += ["", "Growth exponents (log-log least squares): target shapes %.2f against free DOF; "
                  "preload %.2f against coefficients."
                  % (exponent([r["free"] for r in ok], [r["shape"] for r in ok]),
                     exponent([r["coefficients"] for r in ok], [r["forces"] for r in ok]))]
    teddy = [r for r in ok if r["name"] == "Teddy"]
    if teddy:
        sa, sf, fa, ff = baseline(teddy[0])
        lines += ["", "Baseline, same process, Teddy: one wire's target shape %.2f s with analytic gradients, "
                  "%.2f s with finite differences (x%.1f); preload %.3f s against %.3f s (x%.1f)."
                  % (sa, sf, sf / sa, fa, ff, ff / fa)]
    text = "\n".join(lines) + "\n"
    print(text)
    with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "RESULTS-planar.md"), "w") as out:
        out.write(text)


if __name__ == "__main__":
    main()
