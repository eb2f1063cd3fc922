"""Modules of a package as they were at an earlier commit, loaded from git beside the current
ones, so a bench can run an old version as its baseline in the same process."""
import os
import subprocess
import sys
import types

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def load(commit, package, names, prefix, replacements=()):
    """The modules `names` of `package` (dotted, under the repository) at `commit`, in that order
    (dependencies first), each registered as package.<prefix><name>; `from .<name> import`
    among them is redirected, then each (old, new) of `replacements` applied.  Returns the last."""
    sys.path.insert(0, ROOT)
    __import__(package)                     # the package the modules live in
    folder = package.replace(".", "/")
    loaded = None
    for name in names:
        source = subprocess.run(["git", "-C", ROOT, "show", "%s:%s/%s.py" % (commit, folder, name)],
                                check=True, capture_output=True, text=True).stdout
        for other in names:
            source = source.replace("from .%s import" % other, "from .%s%s import" % (prefix, other))
        for old, new in replacements:
            source = source.replace(old, new)
        module = types.ModuleType("%s.%s%s" % (package, prefix, name))
        module.__package__ = package
        sys.modules[module.__name__] = module
        exec(compile(source, "%s:%s.py" % (commit, name), "exec"), module.__dict__)
        loaded = module
    return loaded
