"""FeaturePython document objects.  They keep their data in properties and call
the pure layers through cad/.  Proxy module and class names are part of saved
documents: never rename them."""
import importlib
import pkgutil

from ..cad.freecad_env import import_freecad

import_freecad()   # a no-op inside FreeCAD; from plain Python it finds FreeCAD's modules


def _register_proxy_modules():
    """Import every module of this package, so that every proxy class is in sys.modules.

    While it restores a document FreeCAD imports a proxy's module only when it is
    already imported or lies in a Mod folder (else "blocked import of module ...
    during document restore" and the object loses its proxy).  A script that found
    this package on sys.path is thus fine once it has imported WireWorkbench.features
    (or any module below it) before FreeCAD.openDocument.
    """
    for module in pkgutil.iter_modules(__path__):
        importlib.import_module("%s.%s" % (__name__, module.name))


_register_proxy_modules()
