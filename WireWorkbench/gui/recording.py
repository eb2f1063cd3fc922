"""Commands as lines of Python: run through FreeCADGui.doCommand, they show in the Python
console and in a recorded macro, and the macro replays them without the GUI's panels."""
import sys

import FreeCADGui as Gui

from ..features.base import reporting_to


def record(lines):
    """Run lines through FreeCADGui.doCommand; a WireWBError raised there comes back here
    as itself (doCommand runs the line in __main__ and passes Python exceptions on)."""
    for line in lines:
        Gui.doCommand(line)


def python_of(value):
    """How a value is written in a recorded line: document objects by document and name."""
    if hasattr(value, "Document") and hasattr(value, "Name") and hasattr(value, "TypeId"):
        return "App.getDocument(%r).getObject(%r)" % (value.Document.Name, value.Name)
    if hasattr(value, "Objects") and hasattr(value, "Name"):      # a document
        return "App.getDocument(%r)" % value.Name
    if isinstance(value, (list, tuple)):
        items = ", ".join(python_of(v) for v in value)
        return "[%s]" % items if isinstance(value, list) else "(%s%s)" % (items, "," if len(value) == 1 else "")
    return repr(value)


def call_line(result, function, *args, **kwargs):
    """The line `result = module.function(args...)`, every argument written out."""
    arguments = [python_of(a) for a in args] + ["%s=%s" % (k, python_of(v)) for k, v in kwargs.items()]
    return "%s = %s.%s(%s)" % (result, function.__module__, function.__name__, ", ".join(arguments))


def recorded(result, function, *args, progress=None, **kwargs):
    """Run `result = function(*args, **kwargs)` as a recorded line, reporting to a task
    panel's `progress` meanwhile (the line cannot carry it); returns the value."""
    Gui.addModule(function.__module__)
    with reporting_to(progress):
        Gui.doCommand(call_line(result, function, *args, **kwargs))
    return sys.modules["__main__"].__dict__[result]
