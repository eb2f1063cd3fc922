"""Plan the machine bending of one bend program: simulate, tune (section 5), report.

``plan_machine_bending`` runs the greedy method and the beam search on the
program, the exact minimum when the wire is small, checks the tuned program
again with a fresh simulator, and returns a MachineBendingPlan whose
``to_json`` is the report of ``wirewb tune`` and whose ``program`` is the
machine's bend program (tuned angles in the steps, ``tuned`` filled in as
DESIGN.md's format says).  ``human_bending`` is the list a person follows
after the machine: each tuned point's distance from the wire start, the
angle to bend it to, the direction and the order.
"""
import copy
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import WireWBError
from ..fabrication.bend_program import Tuned
from .machine_model import machine_model
from .simulation import Simulator
from .tuning import BEAM_WIDTH, OMEGA, Tuner, Untunable, exact_minimum


@dataclass
class MachineBendingPlan:
    program: object               # the machine's BendProgram (tuned angles, tuned list)
    target: object                # the design's BendProgram
    machine: str
    tuned_points: list            # [{bend, step, s, machine_angle, target_angle}]
    collision_free: bool
    search: dict
    optimal: object               # exact minimum of tuned points, or None
    timings: dict
    failure: dict = None          # set when no tuning frees the wire
    untuned_collision: dict = None

    @property
    def human_bending(self):
        """For each tuned point, in wire order: where, to what angle, which way, when.
        Angles are signed as in the program: positive turns the wire's direction
        counter-clockwise seen with the bend plane's normal toward you (for a wire made
        on a 2D bender: from above the table, the wire's start behind you)."""
        rows = []
        for order, point in enumerate(sorted(self.tuned_points, key=lambda p: p["s"]), start=1):
            change = point["target_angle"] - point["machine_angle"]
            rows.append({"order": order, "s": point["s"], "bend": point["bend"],
                         "step": point["step"], "angle_to_bend_to": point["target_angle"],
                         "machine_angle": point["machine_angle"], "bend_by": abs(change),
                         "direction": "counter-clockwise" if change > 0 else "clockwise"})
        return rows

    def to_json(self):
        data = {"machine": self.machine,
                "tuned_points": [{"step": p["step"], "s": p["s"], "bend": p["bend"],
                                  "machine_angle": p["machine_angle"],
                                  "target_angle": p["target_angle"]} for p in self.tuned_points],
                "collision_free": self.collision_free, "search": self.search,
                "optimal": self.optimal, "timings": self.timings,
                "human_bending": self.human_bending,
                "untuned_collision": self.untuned_collision}
        if self.failure is not None:
            data["failure"] = self.failure
        return data


def tuned_program(program, result, layout):
    """A copy of program with the bends at the machine angles and ``tuned`` filled in."""
    made = copy.deepcopy(program)
    tuned = []
    for bend, step in enumerate(layout.bend_steps):
        made.steps[step].angle = float(result.angles[bend])
    for point in result.tuned_points(layout):
        tuned.append(Tuned(point["step"], point["machine_angle"], point["target_angle"]))
    made.tuned = tuned
    return made


def plan_machine_bending(program, machine="tuneit-desktop", beam=BEAM_WIDTH, omega=OMEGA,
                         seed=None, exact_if_under=0, progress=None, timings=None,
                         exact_checks=20000):
    """Tune a bend program for a machine (a profile name or MachineModel); see the module.

    Raises Untunable (its message names the bend, Fig. 16) when no tuning frees it, with
    ``plan`` attached: the report of the failed search."""
    model = machine_model(machine) if isinstance(machine, str) else machine
    timings = dict(timings or {})
    program = copy.deepcopy(program)
    program.tuned = []
    start = time.perf_counter()
    untuned = Simulator(program, model).run()
    cpu = {}
    begin_cpu = time.process_time()
    greedy = Tuner(program, model, seed=seed)
    greedy.compute_priority()
    timings["score"] = greedy.timings["score"]
    cpu["score"] = time.process_time() - begin_cpu
    search = {"beam_width": beam, "omega": omega, "seed": seed,
              "bends": greedy.count}
    try:
        greedy_result = greedy.greedy()
        search["greedy_tuned"] = len(greedy_result.tuned)
    except Untunable:
        greedy_result = None
        search["greedy_tuned"] = None
    timings["greedy"] = time.perf_counter() - start - timings["score"]
    cpu["greedy"] = time.process_time() - begin_cpu - cpu["score"]
    searcher = Tuner(program, model, seed=seed, progress=progress, memory=greedy)
    searcher.priority = greedy.priority
    failure = None
    begin, begin_cpu = time.perf_counter(), time.process_time()
    try:
        result = searcher.beam(beam, omega)
    except Untunable as exc:
        result, failure = None, exc
    cpu["search"] = time.process_time() - begin_cpu
    timings["cpu"] = cpu
    stats = searcher.stats
    search.update(nodes=stats.nodes, cro_calls=stats.cro_calls, unit_checks=stats.unit_checks,
                  greedy_cro_calls=greedy.stats.cro_calls)
    timings["search"] = time.perf_counter() - begin
    timings["cro"] = stats.cro_seconds
    optimal = None
    if exact_if_under and greedy.count < exact_if_under and failure is None:
        begin = time.perf_counter()
        optimal, _ = exact_minimum(program, model, max_tuned=len(result.tuned),
                                   max_checks=exact_checks)
        timings["exact"] = time.perf_counter() - begin
        search["exact_finished"] = optimal is not None
    layout = searcher.layout
    untuned_json = untuned.to_json() if untuned is not None else None
    if failure is not None:
        plan = MachineBendingPlan(program, program, model.name, [], False, search, None, timings,
                                  {"message": str(failure), "bend": failure.bend,
                                   "collision": failure.collision.to_json()
                                   if failure.collision is not None else None},
                                  untuned_json)
        failure.plan = plan
        raise failure
    made = tuned_program(program, result, layout)
    # an independent replay of the machine's program, by a fresh simulator
    collision_free = Simulator(made, model).run() is None
    search["beam_tuned"] = len(result.tuned)
    if greedy_result is not None:
        search["greedy_points"] = [int(b) + 1 for b in greedy_result.tuned]
    return MachineBendingPlan(made, program, model.name, result.tuned_points(layout),
                              collision_free, search, optimal, timings, None, untuned_json)


def machine_shape(plan):
    """(machine-made, designed) centre lines of a plan's wire in the program frame."""
    out = []
    for program in (plan.program, plan.target):
        sim = Simulator(program, plan.machine)
        config = sim.configuration(sim.angles())
        out.append(sim.layout.polyline(config.positions, config.frames))
    return tuple(np.asarray(line) for line in out)


def check_planar_wires(programs, machine="diwire", seed=0, beam=BEAM_WIDTH, omega=OMEGA, progress=None):
    """Whether a 2D bender makes each wire of a planar-rod structure as designed, and
    if not, which points to tune (neither paper checks this).

    ``programs``: {name: BendProgram}, one per wire (the planar pipeline's).
    Returns one row per wire: {"wire", "bends", "as_designed", "collision", "tuned_points",
    "collision_free", "untunable"}; ``collision`` is the first collision of the wire as
    designed, ``untunable`` the message when no tuning frees it.  ``progress(fraction,
    message)``, told before each wire and during its search: False stops with WireWBError."""
    model = machine_model(machine) if isinstance(machine, str) else machine
    rows = []
    for index, (name, program) in enumerate(programs.items()):
        def told(fraction, index=index, name=name):
            if progress is not None and not progress((index + fraction) / len(programs),
                                                     "machine bending of wire %s" % name):
                raise WireWBError("the machine-bending check was stopped; nothing was changed")
            return True
        told(0.0)
        row = {"wire": name, "bends": sum(1 for s in program.steps if s.op == "bend"),
               "as_designed": False, "collision": None, "tuned_points": [],
               "collision_free": False, "untunable": None}
        first = Simulator(program, model).run()
        if first is None:
            row.update(as_designed=True, collision_free=True)
        else:
            row["collision"] = first.describe(program)
            try:
                plan = plan_machine_bending(program, model, beam, omega, seed, progress=told)
                row.update(tuned_points=plan.tuned_points, collision_free=plan.collision_free)
            except Untunable as exc:
                row["untunable"] = str(exc)
        rows.append(row)
    return rows
