"""Find and import FreeCAD from a plain Python interpreter (CLI, pytest)."""
import glob
import importlib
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


_QT_APPLICATION = []   # kept alive for the process


def headless_qt_application():
    """TechDraw asks Qt for the application's path while it builds pages; without a Qt
    application (FreeCAD imported headless) each ask prints "QCoreApplication::
    applicationFilePath: Please instantiate the QApplication object first" on stderr, 63
    lines for the demo's booklet.  Make one core application, with the Python binding of
    the Qt that FreeCAD itself loaded (two Qt versions in one process would crash)."""
    App = import_freecad()
    if App.GuiUp or _QT_APPLICATION:
        return
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as maps:
            loaded = maps.read()
    except OSError:         # not Linux: leave Qt alone
        return
    binding = "PySide6" if "libQt6Core" in loaded else "PySide2" if "libQt5Core" in loaded else None
    if binding is None:
        return
    try:
        QtCore = importlib.import_module(binding + ".QtCore")
    except ImportError:
        return
    _QT_APPLICATION.append(QtCore.QCoreApplication.instance() or QtCore.QCoreApplication([]))
