"""The exact DP of fitting as it was before the near-linear fitter (issue 12),
loaded from git so bench/fitting.py can run it as the baseline in the same
process: every vertex a break point, every line direction a start tangent,
each growth window re-evaluated from its start.  Nothing here is copied into
the package; ``load()`` returns that version's ``fit_wire``."""
import git_modules

COMMIT = "e25d8be"   # the last commit with the exact, unpruned DP
MODULES = ("primitives", "segmentation", "fitting")


def load():
    """``fit_wire`` of COMMIT, its tuneit modules renamed ``_exact_*``."""
    return git_modules.load(COMMIT, "WireWorkbench.tuneit", MODULES, "_exact_", [
        ("from . import segmentation", "from . import _exact_segmentation as segmentation")]).fit_wire
