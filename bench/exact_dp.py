"""The exact DP of fitting as it was before the near-linear fitter (issue 12),
loaded from git so bench/fitting.py can run it as the baseline in the same
process: every vertex a break point, every line direction a start tangent,
each growth window re-evaluated from its start.  Nothing here is copied into
the package; ``load()`` returns that version's ``fit_wire``."""
import os
import subprocess
import sys
import types

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
COMMIT = "e25d8be"   # the last commit with the exact, unpruned DP
MODULES = ("primitives", "segmentation", "fitting")


def _source(name):
    return subprocess.run(["git", "-C", ROOT, "show", "%s:WireWorkbench/tuneit/%s.py" % (COMMIT, name)],
                          check=True, capture_output=True, text=True).stdout


def load():
    """``fit_wire`` of COMMIT, its tuneit modules renamed ``_exact_*``."""
    sys.path.insert(0, ROOT)
    import WireWorkbench.tuneit  # noqa: F401  (the package the modules live in)
    loaded = None
    for name in MODULES:
        source = _source(name)
        for other in MODULES:
            source = source.replace("from .%s import" % other, "from ._exact_%s import" % other)
        source = source.replace("from . import segmentation", "from . import _exact_segmentation as segmentation")
        module = types.ModuleType("WireWorkbench.tuneit._exact_" + name)
        module.__package__ = "WireWorkbench.tuneit"
        sys.modules[module.__name__] = module
        exec(compile(source, "%s:%s.py" % (COMMIT, name), "exec"), module.__dict__)
        loaded = module
    return loaded.fit_wire
