"""Planar-rod wires on the bending machine (issue 10, item 5; neither paper checks this): the
rest shapes' bend programs played on the machine's simulator, and per wire whether it is
made as designed or which points must be tuned.  `wirewb planar` and "Make wires" both
run it."""
from ..errors import WireWBError
from ..fabrication import rest_templates
from .machine_model import machine_model
from .plan import check_planar_wires

MACHINE_BENDING_SEED = 0


def made_entries(entries):
    """The wires that get a bend program: not those whose rest shape runs into itself."""
    return [entry for entry in entries if not entry["refused"]]


def wire_programs(result, entries, machine, material):
    """{contour id: BendProgram} of the rest shapes; WireWBError when the machine cannot feed or
    bend one (all are built before any is used)."""
    return {entry["id"]: rest_templates.bend_program(result.rests[entry["id"]], machine, material,
                                                     name="contour %d" % entry["id"])
            for entry in entries}


def check_machine_bending(keys, programs, machine, entries=None, progress=None):
    """Each wire's program played on the machine (`entries`, by default all of keys["wires"]):
    entry["machine_bending"] says whether it is made as designed or which points to tune (the
    beam search, seeded: a run repeats).  ``progress(fraction, message)`` is told before each
    wire and during each search; when it returns False, WireWBError (nothing is kept)."""
    try:
        model = machine_model(machine)
    except WireWBError as exc:        # a user's machine without body solids: say so, do not guess
        keys["machine_bending_skipped"] = str(exc)
        return
    rows = check_planar_wires(programs, model, seed=MACHINE_BENDING_SEED, progress=progress)
    for entry, row in zip(keys["wires"] if entries is None else entries, rows):
        entry["machine_bending"] = {key: row[key] for key in (
            "as_designed", "collision", "tuned_points", "collision_free", "untunable")}


def machine_bending_of(keys, result, machine, material, progress=None):
    """keys["machine"] and each made wire's verdict (check_machine_bending) on its rest shape's
    program; the programs ({contour id: BendProgram}), or None when the machine cannot feed or
    bend one, which keys["machine_bending_skipped"] then names."""
    keys["machine"] = machine.name
    made = made_entries(keys["wires"])
    try:
        programs = wire_programs(result, made, machine, material)
    except WireWBError as exc:
        keys["machine_bending_skipped"] = str(exc)
        return None
    check_machine_bending(keys, programs, machine, made, progress)
    return programs
