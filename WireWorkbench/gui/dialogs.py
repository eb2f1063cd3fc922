"""Messages to the user: one place that commands and task panels share."""
import FreeCAD as App
import FreeCADGui as Gui


def report_error(title, message, details=""):
    """Show a user error in a dialog and the report view; details (a full report) stay folded."""
    App.Console.PrintError("WireWorkbench: %s: %s\n" % (title, message))
    if details:
        App.Console.PrintMessage("WireWorkbench: %s\n" % details.replace("\n", "\nWireWorkbench: "))
    from PySide import QtGui
    first, *rest = message.split("\n")
    box = QtGui.QMessageBox(QtGui.QMessageBox.Warning, "WireWorkbench: " + title, first,
                            QtGui.QMessageBox.Ok, Gui.getMainWindow())
    box.setInformativeText("\n\n".join(rest))   # one paragraph a line
    box.setDetailedText(details)
    box.exec_()
