"""Benchmark: what the pin's springback overshoot changes on the tuning bench's wires.

The tuning bench's wires (bench/tuning.py ROWS: Quick, Draw! sketches at Table 1's
sizes, fitted on the Tune-It desktop machine) are planned twice in one process: on
the built-in profile (no springback: the pin stops at the angle the wire keeps, so
the simulator's verdicts are those of before) and on the same machine with a
calibrated springback (SPRINGBACK, the grbl-bender profile's line: the pin turns
1.08 |a| + 1.5 deg, so the made part swings past every bend and alpha_max 110 deg
keeps 100.5 deg).  Per wire: the untuned verdict, the beam's and greedy's tuned
points, nodes, CRO calls and the search's processor seconds, for both.

Run: PYTHONPATH=. /usr/bin/python3 bench/overshoot.py [ROW ...]
"""
import dataclasses
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from tuning import MACHINE, ROWS, sketch  # noqa: E402
from WireWorkbench.errors import WireWBError  # noqa: E402
from WireWorkbench.fabrication.fabricable import largest_kept_bend  # noqa: E402
from WireWorkbench.profiles import load_machine  # noqa: E402
from WireWorkbench.tuneit.fitting import fit_wire  # noqa: E402
from WireWorkbench.tuneit.machine_model import machine_model  # noqa: E402
from WireWorkbench.tuneit.plan import plan_machine_bending  # noqa: E402
from WireWorkbench.tuneit.simulation import Simulator  # noqa: E402
from WireWorkbench.tuneit.tuning import Untunable  # noqa: E402

SPRINGBACK = {"scale": 1.08, "offset_deg": 1.5}


def plan(program, model):
    start = time.process_time()
    untuned = Simulator(program, model).run()
    try:
        result, failure = plan_machine_bending(program, model, seed=0), None
    except Untunable as exc:
        result, failure = exc.plan, str(exc).split(":")[0]
    seconds = time.process_time() - start
    tuned = [p["bend"] for p in result.tuned_points] if result is not None else None
    return {"untuned": "clear" if untuned is None else "collides (%s, step %d)" % (untuned.kind, untuned.step),
            "tuned": tuned, "greedy": None if result is None else result.search.get("greedy_tuned"),
            "nodes": None if result is None else result.search.get("nodes"),
            "cro": None if result is None else result.search.get("cro_calls"),
            "free": None if result is None else result.collision_free, "failure": failure, "cpu": seconds}


def main(names):
    plain = machine_model(MACHINE)
    calibrated = dataclasses.replace(load_machine(MACHINE), springback=SPRINGBACK)
    sprung = machine_model(calibrated)
    print("load average %.2f; springback %s; alpha_max kept %.1f deg"
          % (os.getloadavg()[0], SPRINGBACK, largest_kept_bend(calibrated)))
    for row in ROWS:
        if names and row[0] not in names:
            continue
        wire = sketch(row[7], row[1], row[2])
        try:
            fit = fit_wire(wire.points, wire.closed, MACHINE, 0.6, material="aluminium-1.5mm", diameter=1.5)
        except WireWBError as exc:      # as bench/tuning.py skips it
            print("%-9s skipped: %s" % (row[0], str(exc)[:90]))
            continue
        bends = [abs(st.angle) for st in fit.program.steps if st.op == "bend"]
        for label, model in (("built-in", plain), ("springback", sprung)):
            out = plan(fit.program, model)
            print("%-9s %-10s bends %3d (largest %.1f deg) untuned %s; tuned %s (greedy %s), nodes %s, "
                  "CRO %s, free %s%s; %.1f s CPU"
                  % (row[0], label, len(bends), max(bends), out["untuned"], out["tuned"], out["greedy"],
                     out["nodes"], out["cro"], out["free"],
                     "; FAILS: " + out["failure"] if out["failure"] else "", out["cpu"]))
            sys.stdout.flush()


if __name__ == "__main__":
    main(sys.argv[1:])
