"""Benchmark: layering and assembly order (Miguel et al. 2016, 4.2) at the paper's sizes.

Inputs: plane sections of an ellipsoid (120 x 90 x 150 mm, 96 points per contour)
with the wire and crossing counts of Table 2 (Teddy 4/10, Duck 5/14,
Airplane 6/18, Car 6/22, Chair 8/38), steel-3mm friction, 15 mm V window;
and, where FreeCAD and ../shared/data are present, the paper's own Teddy and
Duck meshes sliced by 4 to 8 planes.

1. Stability test, per call: the single-LP test (rank + one LP) against the
   paper's basis test (6(P-1) + 1 LPs), both on the same matrices M of every
   wire set of the found order and on random orientations of the full
   structure; answers compared.
2. Whole search (solve_layering), median of 5 runs, with the single-LP test and
   with the paper's basis test in the same search (baseline), and against the
   paper's own times (GLPK, 3.8 GHz, one thread).
3. Growth past the paper's sizes: ellipsoid sections of 10, 12, 16 and 20 wires
   (66 to 266 crossings) and duck.obj cut by 12 planes; one search each, the
   time inside the stability tests' LPs measured in the same run as the
   baseline (what the search cannot avoid), the growth exponent of time over
   crossings, and the peak memory of a second run under tracemalloc.

Run: PYTHONPATH=. /usr/bin/python3 bench/layering.py  (writes bench/RESULTS-layering.md)
"""
import os
import platform
import statistics
import time
import tracemalloc

import numpy as np

from growth import exponent

from WireWorkbench.errors import WireWBError
from WireWorkbench.geometry.vectors import diagonal
from WireWorkbench.planar import contact, layering
from WireWorkbench.planar.generate import TABLE2_SIZES, general_planes, table2_structure
from WireWorkbench.planar.stability import stable_by_basis, stable_by_single_lp

PAPER_SECONDS = {"Teddy": 0.09, "Duck": 0.19, "Airplane": 0.60, "Car": 1.83, "Chair": 22.22}
ORDER = ["Teddy", "Duck", "Airplane", "Car", "Chair"]
FRICTION, WINDOW = 0.32, 15.0
RANDOM_ORIENTATIONS = 40
SEARCH_RUNS = 5
SHARED_MESHES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "..",
                             "shared", "data", "meshes")
REAL_MESHES = [("teddy.obj", 4, "Teddy"), ("duck.obj", 5, "Duck"), ("teddy.obj", 8, None),
               ("duck.obj", 8, None)]
SCALING_SIZES = [(10, 66), (12, 96), (16, 170), (20, 266)]
SCALING_MESH = ("duck.obj", 12)


def test_matrices(structure, result, window, rng):
    """(M, wire count, forces only) of every step of the order and of random orientations."""
    model = contact.contact_model(structure, FRICTION, window)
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
    """Mean seconds per call of each test, answers agreeing, stable count."""
    seconds, answers = {}, {}
    for name, test in (("single", stable_by_single_lp), ("basis", stable_by_basis)):
        start = time.perf_counter()
        answers[name] = [test(m, p, f).stable for m, p, f in cases]
        seconds[name] = (time.perf_counter() - start) / len(cases)
    agree = sum(a == b for a, b in zip(answers["single"], answers["basis"]))
    return seconds["single"], seconds["basis"], agree, sum(answers["single"])


def time_search(structure, window, stability_test):
    seconds, result = [], None
    for _ in range(SEARCH_RUNS):
        start = time.perf_counter()
        result = layering.solve_layering(structure, FRICTION, window, max_lps=10 ** 6,
                                         stability_test=stability_test)
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds), result


def measure(label, structure, window, rng, paper_seconds=None):
    search_s, result = time_search(structure, window, stable_by_single_lp)
    basis_search_s, basis_result = time_search(structure, window, stable_by_basis)
    single_s, basis_s, agree, stable = time_tests(test_matrices(structure, result, window, rng))
    row = dict(label=label, wires=len(structure.contours), crossings=len(structure.crossings),
               cases=len(result.assembly_order) - 1 + RANDOM_ORIENTATIONS, agree=agree, stable=stable,
               single_ms=1e3 * single_s, basis_ms=1e3 * basis_s, search_s=search_s,
               basis_search_s=basis_search_s, nodes=result.search["nodes"], lps=result.search["lps"],
               result_stable=result.stable, metric=result.metric["max"], paper_s=paper_seconds,
               same_result=(result.assembly_order == basis_result.assembly_order
                            and result.metric == basis_result.metric))
    print("%-18s P=%d C=%2d  test: single %.2f ms, basis %.2f ms (x%.1f), %d/%d agree  |  "
          "search %.3f s (basis %.3f s, x%.1f)%s  nodes %d, LPs %d, stable %s"
          % (label, row["wires"], row["crossings"], row["single_ms"], row["basis_ms"],
             row["basis_ms"] / row["single_ms"], agree, row["cases"], search_s, basis_search_s,
             basis_search_s / search_s,
             "" if paper_seconds is None else "; paper %.2f s, x%.0f" % (paper_seconds, paper_seconds / search_s),
             row["nodes"], row["lps"], result.stable), flush=True)
    return row


def sliced_mesh(file_name, count):
    """(structure kept to the contours that can stand, as the report's advice says; V window;
    what the planes cut) of a shared mesh, or None with a note when it cannot be read."""
    try:
        from WireWorkbench.cad.shapes import load_shape_file
        from WireWorkbench.cad.slicing import slice_shape_file
    except ImportError as exc:
        print("real meshes skipped: %s" % exc)
        return None
    path = os.path.join(SHARED_MESHES, file_name)
    if not os.path.exists(path):
        print("real meshes skipped: no %s" % path)
        return None
    try:
        _, (points, _) = load_shape_file(path)
    except WireWBError as exc:
        print("real meshes skipped: %s" % exc)
        return None
    low, high = points.min(axis=0), points.max(axis=0)
    size = diagonal(points)
    structure = slice_shape_file(path, general_planes(low, high, count), spacing=size / 100).structure
    window = size / 30
    first = layering.solve_layering(structure, FRICTION, window)
    kept = structure.subset(sorted(first.assembly_order or first.partial_order))
    return kept, window, "%d contours, %d crossings" % (len(structure.contours), len(structure.crossings))


def real_mesh_rows(rng):
    """Sliced shared meshes, kept to the contours that can stand."""
    rows = []
    for file_name, count, paper_name in REAL_MESHES:
        sliced = sliced_mesh(file_name, count)
        if sliced is None:
            return rows
        kept, window, cut = sliced
        row = measure("%s, %d planes" % (file_name, count), kept, window, rng,
                      PAPER_SECONDS.get(paper_name))
        row["sliced"] = cut
        rows.append(row)
    return rows


def scaling_row(label, structure, window):
    """One search timed with its stability LPs clocked, then its peak memory under tracemalloc."""
    lp_seconds = [0.0]

    def clocked_test(*args, **kwargs):
        start = time.perf_counter()
        answer = stable_by_single_lp(*args, **kwargs)
        lp_seconds[0] += time.perf_counter() - start
        return answer

    start = time.perf_counter()
    result = layering.solve_layering(structure, FRICTION, window, stability_test=clocked_test)
    seconds = time.perf_counter() - start
    tracemalloc.start()
    layering.solve_layering(structure, FRICTION, window)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    row = dict(label=label, wires=len(structure.contours), crossings=len(structure.crossings),
               seconds=seconds, lp_seconds=lp_seconds[0], peak_mb=peak / 1e6, stable=result.stable,
               nodes=result.search["nodes"], lps=result.search["lps"], optimal=result.search["optimal"],
               gap=result.search["gap"], metric=result.metric["max"])
    print("%-22s P=%d C=%3d  search %.3f s (stability LPs %.3f s), peak %.1f MB, nodes %d, LPs %d, "
          "stable %s, optimal %s, gap %s" % (label, row["wires"], row["crossings"], seconds, lp_seconds[0],
                                             row["peak_mb"], row["nodes"], row["lps"], result.stable,
                                             row["optimal"], row["gap"]), flush=True)
    return row


def growth_exponent(rows):
    """Slope of log(search seconds) over log(crossings), least squares."""
    return exponent([r["crossings"] for r in rows], [r["seconds"] for r in rows])


def scaling_rows():
    rows = [scaling_row("ellipsoid %d wires" % wires, table2_structure(wires, crossings), WINDOW)
            for wires, crossings in SCALING_SIZES]
    exponent = growth_exponent(rows)
    print("growth exponent of search time over crossings (ellipsoid rows): %.2f" % exponent)
    sliced = sliced_mesh(*SCALING_MESH)
    if sliced is not None:
        kept, window, cut = sliced
        row = scaling_row("%s, %d planes" % SCALING_MESH, kept, window)
        row["sliced"] = cut
        rows.append(row)
    return rows, exponent


def main():
    rng = np.random.default_rng(2016)
    rows = []
    for name in ORDER:
        rows.append(measure(name + " size", table2_structure(*TABLE2_SIZES[name]), WINDOW, rng,
                            PAPER_SECONDS[name]))
    write_results(rows, real_mesh_rows(rng), *scaling_rows())


def table_lines(rows):
    lines = ["| input | P | C | matrices | stable | answers agree | single LP (ms) | basis (ms) | ratio |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append("| %s | %d | %d | %d | %d | %d/%d | %.2f | %.2f | x%.1f |"
                     % (r["label"], r["wires"], r["crossings"], r["cases"], r["stable"], r["agree"],
                        r["cases"], r["single_ms"], r["basis_ms"], r["basis_ms"] / r["single_ms"]))
    return lines


def search_lines(rows):
    lines = ["| input | P | C | stable | nodes | LPs | search (s) | with basis test (s) | ratio | paper (s) | paper / ours |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        paper = ("%.2f | x%.0f" % (r["paper_s"], r["paper_s"] / r["search_s"])
                 if r["paper_s"] is not None else "- | -")
        lines.append("| %s | %d | %d | %s | %d | %d | %.3f | %.3f | x%.1f | %s |"
                     % (r["label"], r["wires"], r["crossings"], "yes" if r["result_stable"] else "no",
                        r["nodes"], r["lps"], r["search_s"], r["basis_search_s"],
                        r["basis_search_s"] / r["search_s"], paper))
    return lines


def scaling_lines(rows, exponent):
    lines = ["| input | P | C | stable | optimal (gap) | nodes | LPs | search (s) | stability LPs (s) "
             "| search / LPs | peak memory (MB) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append("| %s | %d | %d | %s | %s | %d | %d | %.3f | %.3f | x%.1f | %.1f |"
                     % (r["label"], r["wires"], r["crossings"], "yes" if r["stable"] else "no",
                        "yes" if r["optimal"] else "no (%s)" % r["gap"], r["nodes"], r["lps"], r["seconds"],
                        r["lp_seconds"], r["seconds"] / max(r["lp_seconds"], 1e-9), r["peak_mb"]))
    lines += ["", "Growth exponent of the search time over the crossings (ellipsoid rows, least squares "
              "in log-log): %.2f." % exponent]
    return lines


def write_results(rows, mesh_rows, growth_rows, exponent):
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "RESULTS-layering.md")
    everything = rows + mesh_rows
    lines = [
        "# Layering and assembly order (Miguel et al. 2016, 4.2)",
        "",
        "`PYTHONPATH=. /usr/bin/python3 bench/layering.py` on %s, Python %s, one process, one thread."
        % (platform.machine(), platform.python_version()),
        "",
        "Inputs: (1) plane sections of an ellipsoid (120 x 90 x 150 mm, 96 points per contour) in",
        "groups of parallel planes, giving the wire and crossing counts of the paper's Table 2;",
        "(2) the shared teddy.obj and duck.obj (the paper's Teddy and Duck models) sliced by 4 to 8",
        "planes in general position (points every 1/100 of the size), kept to the contours that can",
        "stand, as the report's advice says (islands such as ears cross too few wires).",
        "steel-3mm friction (mu 0.32); V window 15 mm (meshes: 1/30 of their size).",
        "",
        "## Stability test per call: single LP (rank + 1 LP) against the paper's basis test (6(P-1)+1 LPs)",
        "",
        "Same matrices for both, in the same run: M of every step of the found order (forces only",
        "for the root pair) and of %d random orientations of the whole structure. Mean time per call."
        % RANDOM_ORIENTATIONS,
        "",
    ] + table_lines(everything) + [
        "",
        "## Whole search (solve_layering), median of %d runs" % SEARCH_RUNS,
        "",
        "Baseline in the same run: the same search with the paper's basis test at every node.",
        "The paper's times: GLPK, 3.8 GHz desktop, one thread, on its own models (the generated",
        "inputs match their sizes, not their shapes; teddy.obj and duck.obj are the same models,",
        "sliced by our planes, not the paper's).",
        "",
    ] + search_lines(everything) + [
        "",
        "Both searches return the same order and metric: %s."
        % ("yes, on every input" if all(r["same_result"] for r in everything) else "NO, see the rows"),
        "Goal for the 8-wire, 38-crossing size: under 1 s (paper: 22.22 s); measured %.3f s."
        % rows[-1]["search_s"],
        "",
        "Optimal metric of eq. (2) found (max e_c): %s. On convex shapes one wire of every"
        % ", ".join("%s %.3f" % (r["label"], r["metric"]) for r in everything),
        "crossing lies inside and must hook outward, so every optimum inverts one bisector per",
        "crossing (e_c close to 2).",
        "",
    ]
    if mesh_rows:
        lines += ["Meshes as sliced: " + "; ".join("%s: %s" % (r["label"], r["sliced"]) for r in mesh_rows)
                  + ".", ""]
    lines += [
        "## Past the paper's sizes: growth, memory",
        "",
        "Ellipsoid sections in three groups of parallel planes (10 to 20 wires) and duck.obj cut by",
        "12 planes in general position, kept to the contours that can stand; one search each",
        "(default LP budget). Baseline in the same run: the time spent in the stability tests' LPs",
        "(rank checks included), which the search cannot avoid. Peak memory: a second run under",
        "tracemalloc. Goals: 20 wires and duck.obj 12 planes under 2 s, 20 wires under 200 MB.",
        "",
    ] + scaling_lines(growth_rows, exponent) + [""]
    if any("sliced" in r for r in growth_rows):
        lines += ["As sliced: " + "; ".join("%s: %s" % (r["label"], r["sliced"]) for r in growth_rows
                                            if "sliced" in r) + ".", ""]
    with open(path, "w", encoding="utf-8") as handle:
        handle.write("\n".join(lines))
    print("results in %s" % path)


if __name__ == "__main__":
    main()
