"""Find and import FreeCAD from a plain Python interpreter (CLI, pytest)."""
import glob
import os
import sys

from ..errors import WireWBError

CANDIDATES = (
    "/usr/lib/freecad-python3/lib",   # Debian, Ubuntu
    "/usr/lib/freecad/lib",
    "/usr/local/lib/freecad/lib",
    "/usr/local/lib",
    "/opt/freecad/lib",
    "/usr/lib64/freecad/lib64",       # Fedora
)


def freecad_lib_dirs():
    dirs = []
    if os.environ.get("WIREWB_FREECAD_LIB"):
        dirs.append(os.environ["WIREWB_FREECAD_LIB"])
    dirs.extend(CANDIDATES)
    dirs.extend(sorted(glob.glob("/opt/*/usr/lib")))   # extracted AppImages
    return dirs


def import_freecad():
    """Return the FreeCAD module, adding its library folder to sys.path if needed."""
    if "FreeCAD" in sys.modules:
        return sys.modules["FreeCAD"]
    for folder in [None] + freecad_lib_dirs():
        if folder is not None:
            if not glob.glob(os.path.join(folder, "FreeCAD*.so")):
                continue
            if folder not in sys.path:
                sys.path.append(folder)
        try:
            import FreeCAD  # noqa: F401  (the import is the point)
            return FreeCAD
        except ImportError:
            continue
    raise WireWBError("FreeCAD not found: install it (make setup) or set WIREWB_FREECAD_LIB "
                      "to the folder holding FreeCAD.so")
