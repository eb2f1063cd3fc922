"""Earlier fitters loaded from git, so bench/fitting.py can run them as baselines in the
same process: ``load()`` the exact DP as it was before the near-linear fitter (issue 12):
every vertex a break point, every line direction a start tangent, each growth window
re-evaluated from its start; ``load(commit)`` the fitter of any other commit (bench/fitting.py's
BEFORE: main before the latest change), with the polyline helpers of that commit.  Nothing here
is copied into the package; ``load`` returns that version's ``fit_wire``."""
import git_modules

COMMIT = "e25d8be"   # the last commit with the exact, unpruned DP
MODULES = ("primitives", "segmentation", "fitting")


def load(commit=COMMIT):
    """``fit_wire`` of ``commit``, its tuneit modules and the polyline helpers they measure with
    (geometry/polyline.py) renamed ``_<commit>_*``."""
    prefix = "_%s_" % commit
    git_modules.load(commit, "WireWorkbench.geometry", ("polyline",), prefix)
    return git_modules.load(commit, "WireWorkbench.tuneit", MODULES, prefix, [
        ("from ..geometry.polyline import", "from ..geometry.%spolyline import" % prefix),
        ("from . import segmentation", "from . import %ssegmentation as segmentation" % prefix)]).fit_wire
