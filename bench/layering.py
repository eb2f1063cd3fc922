"""Benchmark: layering and assembly order (Miguel et al. 2016, 4.2) at the paper's sizes.

Inputs: plane sections of an ellipsoid (120 x 90 x 150 mm, 96 points per contour)
with the wire and crossing counts of Table 2 (Teddy 4/10, Duck 5/14,
Airplane 6/18, Car 6/22, Chair 8/38), steel-3mm friction, 15 mm V window.

1. Stability test, per call: the single-LP test (rank + one LP) against the
   paper's basis test (6(P-1) + 1 LPs), both on the same matrices M of every
   wire set of the found order and on random orientations of the full
   structure; answers compared.
2. Whole search (solve_layering), median of 5 runs, with the single-LP test and
   with the paper's basis test in the same search (baseline), and against the
   paper's own times (GLPK, 3.8 GHz, one thread).

Run: PYTHONPATH=. /usr/bin/python3 bench/layering.py  (writes bench/RESULTS-layering.md)
"""
import os
import platform
import statistics
import time

import numpy as np

from WireWorkbench.planar import contact, layering
from WireWorkbench.planar.generate import TABLE2_SIZES, table2_structure
from WireWorkbench.planar.stability import stable_by_basis, stable_by_single_lp

PAPER_SECONDS = {"Teddy": 0.09, "Duck": 0.19, "Airplane": 0.60, "Car": 1.83, "Chair": 22.22}
ORDER = ["Teddy", "Duck", "Airplane", "Car", "Chair"]
FRICTION, WINDOW = 0.32, 15.0
RANDOM_ORIENTATIONS = 40
SEARCH_RUNS = 5


def test_matrices(structure, result, rng):
    """(M, wire count, forces only) of every step of the order and of random orientations."""
    model = contact.contact_model(structure, FRICTION, WINDOW)
    signs = np.array([contact.SIGN_OF_CONFIGURATION[d.configuration] for d in result.crossings])
    position = {cid: k for k, cid in enumerate(model.contour_ids)}
    cases = []
    for count in range(2, len(result.assembly_order) + 1):
        wires = [position[c] for c in result.assembly_order[:count]]
        cases.append((model.matrix(signs, wires, count == 2), count, count == 2))
    for _ in range(RANDOM_ORIENTATIONS):
        cases.append((model.matrix(rng.choice([-1, 1], size=len(signs))), model.wire_count, False))
    return cases


def time_tests(cases):
    timings, agree, stable = {}, 0, 0
    for name, test in (("single", stable_by_single_lp), ("basis", stable_by_basis)):
        start = time.perf_counter()
        answers = [test(m, p, f).stable for m, p, f in cases]
        timings[name] = (time.perf_counter() - start) / len(cases)
        timings[name + "_answers"] = answers
    agree = sum(a == b for a, b in zip(timings["single_answers"], timings["basis_answers"]))
    stable = sum(timings["single_answers"])
    return timings["single"], timings["basis"], agree, stable


def time_search(structure, stability_test):
    seconds, result = [], None
    for _ in range(SEARCH_RUNS):
        start = time.perf_counter()
        result = layering.solve_layering(structure, FRICTION, WINDOW, max_lps=10 ** 6,
                                         stability_test=stability_test)
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds), result


def main():
    rng = np.random.default_rng(2016)
    rows = []
    for name in ORDER:
        wires, crossings = TABLE2_SIZES[name]
        structure = table2_structure(wires, crossings)
        search_s, result = time_search(structure, stable_by_single_lp)
        basis_search_s, basis_result = time_search(structure, stable_by_basis)
        cases = test_matrices(structure, result, rng)
        single_s, basis_s, agree, stable = time_tests(cases)
        rows.append(dict(name=name, wires=wires, crossings=crossings, cases=len(cases), agree=agree,
                         stable=stable, single_ms=1e3 * single_s, basis_ms=1e3 * basis_s,
                         search_s=search_s, basis_search_s=basis_search_s,
                         nodes=result.search["nodes"], lps=result.search["lps"],
                         basis_lps=basis_result.search["lps"], result_stable=result.stable,
                         same_result=(result.assembly_order == basis_result.assembly_order and
                                      result.metric == basis_result.metric),
                         metric=result.metric["max"]))
        r = rows[-1]
        print("%-8s P=%d C=%2d  test: single %.2f ms, basis %.2f ms (x%.1f), %d/%d agree  |  "
              "search %.3f s (basis %.3f s, x%.1f; paper %.2f s, x%.0f)  nodes %d, LPs %d, stable %s"
              % (name, wires, crossings, r["single_ms"], r["basis_ms"], r["basis_ms"] / r["single_ms"],
                 agree, len(cases), search_s, basis_search_s, basis_search_s / search_s,
                 PAPER_SECONDS[name], PAPER_SECONDS[name] / search_s, r["nodes"], r["lps"], result.stable),
              flush=True)
    write_results(rows)


def write_results(rows):
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "RESULTS-layering.md")
    lines = [
        "# Layering and assembly order (Miguel et al. 2016, 4.2)",
        "",
        "`PYTHONPATH=. /usr/bin/python3 bench/layering.py` on %s, Python %s, one process, one thread."
        % (platform.machine(), platform.python_version()),
        "",
        "Inputs: plane sections of an ellipsoid (120 x 90 x 150 mm, 96 points per contour) in groups",
        "of parallel planes, giving the wire and crossing counts of the paper's Table 2;",
        "steel-3mm friction (mu 0.32), 15 mm V window.",
        "",
        "## Stability test per call: single LP (rank + 1 LP) against the paper's basis test (6(P-1)+1 LPs)",
        "",
        "Same matrices for both, in the same run: M of every step of the found order (forces only",
        "for the root pair) and of %d random orientations of the whole structure. Mean time per call."
        % RANDOM_ORIENTATIONS,
        "",
        "| model size | P | C | matrices | stable | answers agree | single LP (ms) | basis (ms) | ratio |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append("| %s | %d | %d | %d | %d | %d/%d | %.2f | %.2f | x%.1f |"
                     % (r["name"], r["wires"], r["crossings"], r["cases"], r["stable"], r["agree"],
                        r["cases"], r["single_ms"], r["basis_ms"], r["basis_ms"] / r["single_ms"]))
    lines += [
        "",
        "## Whole search (solve_layering), median of %d runs" % SEARCH_RUNS,
        "",
        "Baseline in the same run: the same search with the paper's basis test at every node.",
        "The paper's times: GLPK, 3.8 GHz desktop, one thread, on its own models of these sizes",
        "(different geometry: the ratio to the paper compares sizes, not shapes).",
        "",
        "| model size | P | C | stable | nodes | LPs | search (s) | with basis test (s) | ratio | paper (s) | paper / ours |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append("| %s | %d | %d | %s | %d | %d | %.3f | %.3f | x%.1f | %.2f | x%.0f |"
                     % (r["name"], r["wires"], r["crossings"], "yes" if r["result_stable"] else "no",
                        r["nodes"], r["lps"], r["search_s"], r["basis_search_s"],
                        r["basis_search_s"] / r["search_s"], PAPER_SECONDS[r["name"]],
                        PAPER_SECONDS[r["name"]] / r["search_s"]))
    lines += [
        "",
        "Both searches return the same order and metric: %s. Goal for the 8-wire, 38-crossing size:"
        % ("yes, on every size" if all(r["same_result"] for r in rows) else "NO, see the rows"),
        "under 1 s (paper: 22.22 s); measured %.3f s." % rows[-1]["search_s"],
        "",
        "Optimal metric of eq. (2) found (max e_c): %s. On these convex shapes one wire of every"
        % ", ".join("%s %.3f" % (r["name"], r["metric"]) for r in rows),
        "crossing lies inside and must hook outward, so every optimum inverts one bisector per",
        "crossing (e_c close to 2).",
        "",
    ]
    with open(path, "w", encoding="utf-8") as handle:
        handle.write("\n".join(lines))
    print("results in %s" % path)


if __name__ == "__main__":
    main()
