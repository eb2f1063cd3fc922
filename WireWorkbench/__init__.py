"""WireWorkbench: wire sculptures from FreeCAD shapes and line drawings.

Layers (imports point downward only):
  geometry/, planar/, tuneit/, fabrication/  pure Python + numpy, no FreeCAD
  cad/        the only place that converts FreeCAD shapes to plain data and back
  features/   FeaturePython document objects
  gui/        commands, task panels, view providers
  cli/        the same pipelines for scripts (./wirewb)
"""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEPENDENCIES = os.path.join(ROOT, ".deps")    # what tools/setup-debian.sh installs beside us
if os.path.isdir(DEPENDENCIES) and DEPENDENCIES not in sys.path:
    sys.path.append(DEPENDENCIES)             # after the system's packages: they win a tie
RESOURCES = os.path.join(ROOT, "resources")
ICONS = os.path.join(RESOURCES, "icons")
__version__ = "0.1.0"
