"""Benchmark: CRO's candidate angles checked together against one at a time (same process).

The tuning bench's wires (bench/tuning.py ROWS, fitted as there) are planned by
plan_machine_bending (seed 0) twice in one process: once with the tuner's
gathering of verdicts ahead switched off (Tuner._prefill a no-op: every trial's
units checked one at a time, as before), once as shipped (the next trials of a
bend checked together, Simulator.check_units).  The answers must be the same:
tuned points with their angles, nodes, CRO calls and unit checks; the ratio is
of the plan's processor time (score + search, timings["cpu"]; the whole plan,
greedy included, in brackets).

Run: PYTHONPATH=. /usr/bin/python3 bench/cro_batch.py [ROW ...]
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from tuning import MACHINE, ROWS, sketch  # noqa: E402
from WireWorkbench.errors import WireWBError  # noqa: E402
from WireWorkbench.tuneit import tuning  # noqa: E402
from WireWorkbench.tuneit.fitting import fit_wire  # noqa: E402
from WireWorkbench.tuneit.plan import plan_machine_bending  # noqa: E402


def answer(plan):
    return ([(p["bend"], round(p["machine_angle"], 9)) for p in plan.tuned_points],
            plan.search["nodes"], plan.search["cro_calls"], plan.search["unit_checks"])


def main(names):
    batched = tuning.Tuner._prefill
    print("load average %.2f" % os.getloadavg()[0])
    print("| row | bends | one at a time: score + search CPU s (whole plan) | together | ratio | same answer |")
    print("|---|---:|---:|---:|---:|---|")
    for row in ROWS:
        if names and row[0] not in names:
            continue
        wire = sketch(row[7], row[1], row[2])
        try:
            program = fit_wire(wire.points, wire.closed, MACHINE, 0.6, material="aluminium-1.5mm",
                               diameter=1.5).program
        except WireWBError:
            continue          # Cat and Motorbike: as bench/tuning.py, the fit refuses them
        runs = []
        for prefill in (lambda self, trials, units: None, batched):
            tuning.Tuner._prefill = prefill
            plan = plan_machine_bending(program, MACHINE, seed=0)
            cpu = plan.timings["cpu"]
            runs.append((cpu["score"] + cpu["search"], sum(cpu.values()), answer(plan), plan.search["bends"]))
        tuning.Tuner._prefill = batched
        (alone, alone_all, first, bends), (together, together_all, second, _) = runs
        print("| %s | %d | %.2f (%.2f) | %.2f (%.2f) | %.2fx | %s |"
              % (row[0], bends, alone, alone_all, together, together_all,
                 alone / together, "yes" if first == second else "NO: %s / %s" % (first, second)))
        sys.stdout.flush()


if __name__ == "__main__":
    main(sys.argv[1:])
