"""Messages to the user: one place that commands and task panels share."""
import FreeCAD as App
import FreeCADGui as Gui


def report_error(title, message):
    """Show a user error in a dialog and the report view."""
    App.Console.PrintError("WireWorkbench: %s: %s\n" % (title, message))
    from PySide import QtGui
    QtGui.QMessageBox.warning(Gui.getMainWindow(), "WireWorkbench: " + title, message)
