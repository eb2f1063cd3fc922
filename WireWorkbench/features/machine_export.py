"""Machine programs from the bend programs of document objects (File > Export and a command).

Objects that carry a bend program (a FittedWire's BendProgram property) are
exported with fabrication.exporters; every file is written whole or not at all.
"""
import json
import os

from ..errors import WireWBError
from ..fabrication.bend_program import from_json
from ..fabrication.exporters import FORMATS, MODULES, default_machine, export_program
from ..fileio import write_atomically

# File > Export picks the format from the extension; .txt is shared by two dialects,
# so those go through the "Export machine program" command instead
FORMAT_OF_EXTENSION = {ext: name for name, (_, ext) in FORMATS.items()
                       if [e for _, e in FORMATS.values()].count(ext) == 1}


def bend_program_of(obj):
    text = getattr(obj, "BendProgram", "")
    if not text:
        raise WireWBError("%s has no bend program: fit it for bending first" % obj.Label)
    return from_json(json.loads(text), source=obj.Label)


def output_paths(path, objects):
    """One file per object: the given path for one, path stem + label for several."""
    if len(objects) == 1:
        return [path]
    stem, ext = os.path.splitext(path)
    return ["%s-%s%s" % (stem, "".join(c if c.isalnum() else "_" for c in o.Label), ext) for o in objects]


def export_objects(objects, path, format_name, machine=None):
    """Write each object's machine program; nothing is written if any of them fails."""
    if not objects:
        raise WireWBError("select the fitted wires to export")
    if format_name not in MODULES:
        raise WireWBError("unknown machine format '%s'; known: %s" % (format_name, ", ".join(MODULES)))
    contents = []
    for obj in objects:
        try:
            program = bend_program_of(obj)
            contents.append(export_program(program, format_name, machine or default_machine(format_name, program)))
        except WireWBError as exc:
            raise WireWBError("%s: %s" % (obj.Label, exc)) from None
    paths = output_paths(path, objects)
    for target, content in zip(paths, contents):
        write_atomically(target, content)
    return paths


def export(objects, filename):
    """FreeCAD's export hook (registered in Init.py for the unambiguous extensions)."""
    ext = os.path.splitext(filename)[1].lower()
    if ext not in FORMAT_OF_EXTENSION:
        raise WireWBError("WireWorkbench cannot tell the machine format of '%s'; use the "
                          "'Export machine program' command" % ext)
    with_programs = [o for o in objects if getattr(o, "BendProgram", "")]
    return export_objects(with_programs, filename, FORMAT_OF_EXTENSION[ext])
