# WireWorkbench GUI entry point (FreeCAD runs this file for every Mod folder).
# FreeCAD executes it with separate globals and locals, so class bodies and
# methods cannot see its top-level names: every import happens where it is used.
import FreeCADGui as Gui


class WireWorkbench(Gui.Workbench):
    MenuText = "WireWorkbench"
    ToolTip = "Wire sculptures from shapes and drawings, for bending machines"

    def __init__(self):
        import os
        import WireWorkbench as package
        self.__class__.Icon = os.path.join(package.ICONS, "WireWorkbench.svg")

    def Initialize(self):
        import FreeCADGui
        import WireWorkbench as package
        from WireWorkbench.gui import commands
        FreeCADGui.addIconPath(package.ICONS)
        names = commands.register()
        self.appendToolbar("WireWorkbench", names)
        self.appendMenu("WireWorkbench", names)

    def GetClassName(self):
        return "Gui::PythonWorkbench"


Gui.addWorkbench(WireWorkbench())
# objects made before the workbench is first activated (a script, a macro) get view providers too
import WireWorkbench.gui.view_providers  # noqa: E402,F401
