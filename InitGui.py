# WireWorkbench GUI entry point (FreeCAD runs this file for every Mod folder).
import os

import FreeCADGui as Gui

import WireWorkbench as wirewb_package


class WireWorkbench(Gui.Workbench):
    MenuText = "WireWorkbench"
    ToolTip = "Wire sculptures from shapes and drawings, for bending machines"
    Icon = os.path.join(wirewb_package.ICONS, "WireWorkbench.svg")

    def Initialize(self):
        from WireWorkbench.gui import commands
        Gui.addIconPath(wirewb_package.ICONS)
        names = commands.register()
        self.appendToolbar("WireWorkbench", names)
        self.appendMenu("WireWorkbench", names)

    def GetClassName(self):
        return "Gui::PythonWorkbench"


Gui.addWorkbench(WireWorkbench())
