"""FeaturePython document objects.  They keep their data in properties and call
the pure layers through cad/.  Proxy module and class names are part of saved
documents: never rename them."""
from ..cad.freecad_env import import_freecad

import_freecad()   # a no-op inside FreeCAD; from plain Python it finds FreeCAD's modules
