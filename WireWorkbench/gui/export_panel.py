"""Task panel of "Export machine program": format, machine profile and file."""
import os

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui

from ..errors import WireWBError
from ..fabrication.exporters import FORMATS, default_machine
from ..profiles import list_profiles
from .dialogs import report_error
from .recording import recorded
from .widgets import combo

PARAMETERS = "User parameter:BaseApp/Preferences/Mod/WireWorkbench/Export"


class ExportTaskPanel:
    def __init__(self, objects):
        from ..features.machine_export import bend_program_of
        self.objects = objects
        self.program = bend_program_of(objects[0])   # its machine comes first for each format
        self.params = App.ParamGet(PARAMETERS)
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("Export machine program")
        layout = QtGui.QFormLayout(self.form)
        self.formats = sorted(FORMATS)
        self.format = combo(["%s: %s" % (name, FORMATS[name][0]) for name in self.formats])
        self.machine = combo(list_profiles("machines"))
        self.path = QtGui.QLineEdit()
        browse = QtGui.QPushButton("Browse...")
        browse.clicked.connect(self.browse)
        row = QtGui.QHBoxLayout()
        row.addWidget(self.path)
        row.addWidget(browse)
        layout.addRow("Format", self.format)
        layout.addRow("Machine", self.machine)
        layout.addRow("File", row)
        layout.addRow(QtGui.QLabel("%d wire(s); several go to one file each" % len(objects)))
        self.format.currentIndexChanged.connect(self.format_changed)
        last = self.params.GetString("Format", "grbl")
        self.format.setCurrentIndex(self.formats.index(last) if last in self.formats else 0)
        self.format_changed()
        folder = self.params.GetString("Folder", os.path.expanduser("~"))
        self.path.setText(os.path.join(folder, objects[0].Label.replace(" ", "_") + self.extension()))

    def format_name(self):
        return self.formats[self.format.currentIndex()]

    def extension(self):
        return FORMATS[self.format_name()][1]

    def format_changed(self, *_):
        try:
            name = default_machine(self.format_name(), self.program).name
            self.machine.setCurrentIndex(self.machine.findText(name))
        except WireWBError:
            pass   # a profile that does not load: keep the user's machine
        stem = os.path.splitext(self.path.text())[0]
        if stem:
            self.path.setText(stem + self.extension())

    def browse(self):
        path, _ = QtGui.QFileDialog.getSaveFileName(self.form, "Export machine program", self.path.text(),
                                                    "*%s" % self.extension())
        if path:
            self.path.setText(path)

    def accept(self):
        from ..features.machine_export import export_objects
        try:
            paths = recorded("exported", export_objects, self.objects, self.path.text(), self.format_name(),
                             self.machine.currentText())
        except WireWBError as exc:
            report_error("Export machine program", str(exc))
            return False
        self.params.SetString("Format", self.format_name())
        self.params.SetString("Folder", os.path.dirname(os.path.abspath(self.path.text())))
        for path in paths:
            App.Console.PrintMessage("WireWorkbench: wrote %s\n" % path)
        Gui.Control.closeDialog()
        return True

    def reject(self):
        Gui.Control.closeDialog()
        return True
