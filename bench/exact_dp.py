"""Earlier fitters loaded from git, so bench/fitting.py can run them as baselines in the
same process: ``load()`` the exact DP as it was before the near-linear fitter (issue 12):
every vertex a break point, every line direction a start tangent, each growth window
re-evaluated from its start; ``load(PREVIOUS)`` the fitter of session 2 (breaks thinned
by break_points on every input vertex, refined once around the joints).  Nothing here
is copied into the package; ``load`` returns that version's ``fit_wire``."""
import os
import subprocess
import sys
import types

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
COMMIT = "e25d8be"   # the last commit with the exact, unpruned DP
PREVIOUS = "e92231c"  # the last commit before the thinned, multilevel DP
MODULES = ("primitives", "segmentation", "fitting")


def _source(name, commit):
    return subprocess.run(["git", "-C", ROOT, "show", "%s:WireWorkbench/tuneit/%s.py" % (commit, name)],
                          check=True, capture_output=True, text=True).stdout


def load(commit=COMMIT):
    """``fit_wire`` of ``commit``, its tuneit modules renamed ``_<commit>_*``."""
    sys.path.insert(0, ROOT)
    import WireWorkbench.tuneit  # noqa: F401  (the package the modules live in)
    loaded = None
    for name in MODULES:
        source = _source(name, commit)
        prefix = "_%s_" % commit
        for other in MODULES:
            source = source.replace("from .%s import" % other, "from .%s%s import" % (prefix, other))
        source = source.replace("from . import segmentation", "from . import %ssegmentation as segmentation" % prefix)
        module = types.ModuleType("WireWorkbench.tuneit." + prefix + name)
        module.__package__ = "WireWorkbench.tuneit"
        sys.modules[module.__name__] = module
        exec(compile(source, "%s:%s.py" % (commit, name), "exec"), module.__dict__)
        loaded = module
    return loaded.fit_wire
