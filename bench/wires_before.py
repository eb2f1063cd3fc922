"""The wires stage as it was at the start of issue 9's sixth session (7187821), loaded from git
so that bench/planar.py can run it as the baseline in the same process.  Nothing here is copied
into the package; ``load()`` returns that version's ``build_wires``."""
import git_modules

COMMIT = "7187821"   # main when the session started
MODULES = ("target_shape", "rest_shape", "forces", "load_capacity", "made_wires")   # dependencies first


def load():
    """``build_wires`` of COMMIT, its changed planar modules renamed ``_before_*``."""
    return git_modules.load(COMMIT, "WireWorkbench.planar", MODULES, "_before_", [
        ("from . import contact, forces as forces_of, load_capacity, rest_shape, target_shape",
         "from . import contact\nfrom . import _before_forces as forces_of, _before_load_capacity as "
         "load_capacity, _before_rest_shape as rest_shape, _before_target_shape as target_shape")]).build_wires
