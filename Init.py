# WireWorkbench console-mode entry point: FreeCAD runs it in freecadcmd too, so it
# stays small and imports nothing heavy.  The package itself is on sys.path.
import FreeCAD

FreeCAD.addExportType("WireWorkbench machine program (*.gcode *.g *.bin *.csv)",
                      "WireWorkbench.features.machine_export")
