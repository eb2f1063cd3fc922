"""Machine programs from bend programs: one module per firmware dialect.

Each format module has NAME, DESCRIPTION, EXTENSION, BINARY, COMPENSATED (its bend
angles carry the machine's springback compensation), PROTOCOL (how the serial
sender talks to it: "grbl", "line", "timed", or "" for files that are not
streamed), ``settings(machine)``, ``lines(program, machine, start_step)`` (the
job as tagged Lines, for the sender), ``render(program, machine, header,
timestamp)`` (the file: str, or bytes for a binary protocol) and
``parse(data, machine)`` (the file back into operations, for round trips and
dry runs).  HOLDS_PIN says the format makes interpolated arcs with the pin held
out (grbl); ``feed_made(mm)``, where present, what its firmware feeds for a
whole-mm command (the DIWires' whole steps).  All are stateless: they validate, compute and return.

The GUI and CLI use only ``FORMATS``, ``export_program`` and ``parse_program``.
"""
from ...errors import WireWBError
from ...profiles import Machine, list_profiles, load_machine
from . import common, diwire_ascii, diwire_binary, fabmo, grbl, htm, lra

MODULES = {module.NAME: module for module in (grbl, fabmo, diwire_ascii, htm, diwire_binary, lra)}

# name -> (description, file extension), for file dialogs and --format choices
FORMATS = {name: (module.DESCRIPTION, module.EXTENSION) for name, module in MODULES.items()}


def module_for(format_name):
    try:
        return MODULES[format_name]
    except KeyError:
        raise WireWBError("unknown machine format '%s'; known: %s"
                          % (format_name, ", ".join(MODULES))) from None


# For a format no profile is made for, when the program names no machine either (LRA is
# geometry for another CAM: any machine's limits will do; this is the Tune-It paper's machine).
FALLBACK_MACHINE = "tuneit-desktop"


def machine_choice(format_name, program, name=None):
    """(machine, why) for exporting or sending ``program`` in one format; the one rule of the
    CLI, GUI, demo and send.

    ``name`` (--machine) wins; else the program's own machine if it speaks the format; else the
    first profile made for the format; else the program's machine (a format such as LRA suits
    any machine); else FALLBACK_MACHINE.  The calibration used (springback, FabMo pin offsets)
    is always the chosen machine's: a program's angles are the wire's geometry, and springback
    belongs to the machine that bends it.
    """
    if name:
        return load_machine(name), "--machine"
    own = load_machine(program.machine) if program.machine else None
    if own is not None and own.extra.get("format") == format_name:
        return own, "the program's machine"
    made_for = [profile for profile in map(load_machine, list_profiles("machines"))
                if profile.extra.get("format") == format_name]
    if made_for:
        whose = ("the program names no machine" if own is None
                 else "the program's machine %s speaks %s" % (own.name, own.extra.get("format") or "no format"))
        return made_for[0], "the default machine for %s (%s)" % (format_name, whose)
    if own is not None:
        return own, "the program's machine (any machine suits %s)" % format_name
    return load_machine(FALLBACK_MACHINE), "the program names no machine and no profile is made for %s" % format_name


def default_machine(format_name, program):
    return machine_choice(format_name, program)[0]


def machine_profile(machine):
    return machine if isinstance(machine, Machine) else load_machine(machine)


def export_program(program, format_name, machine, header=True, timestamp=None):
    """The program as the text (str) or bytes of one format, for one machine profile.

    ``machine`` is a Machine or a profile name.  ``timestamp`` (a string) goes
    into the header only when given, so that output is reproducible by default.
    Raises WireWBError naming the step for any limit the program breaks.
    """
    return module_for(format_name).render(program, machine_profile(machine), header=header,
                                          timestamp=timestamp)


def job_lines(program, format_name, machine, start_step=0):
    """The Lines a sender streams, from ``start_step`` on."""
    if not 0 <= start_step < len(program.steps):
        raise WireWBError("cannot start at step %d: the program has steps 0 to %d"
                          % (start_step, len(program.steps) - 1))
    return module_for(format_name).lines(program, machine_profile(machine), start_step)


def parse_program(data, format_name, machine, template=None):
    """A file of one format back into a BendProgram (springback removed)."""
    module = module_for(format_name)
    profile = machine_profile(machine)
    return common.program_from_ops(module.parse(data, profile), profile, template,
                                   compensated=module.COMPENSATED, feed_made=getattr(module, "feed_made", None))


def program_from_lines(lines, format_name, machine):
    """What a stream of job lines makes, read back by the format's own parser (for dry runs)."""
    module = module_for(format_name)
    data = b"".join(line.data for line in lines)
    return parse_program(data if module.BINARY else data.decode("ascii"), format_name, machine)
