"""Task panel of "Fit for bending": machine, material, epsilon and method.

The last values used are remembered in FreeCAD's parameters; OK commits the
new fitted wires as one undoable step, Cancel aborts it.
"""
import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui

from ..errors import WireWBError
from ..profiles import list_profiles
from ..tuneit.fitting import METHODS
from .dialogs import report_error
from .widgets import combo

PARAMETERS = "User parameter:BaseApp/Preferences/Mod/WireWorkbench/Fit"


class FitTaskPanel:
    def __init__(self, selection):
        self.selection = selection   # [(object, [edge names])]
        self.params = App.ParamGet(PARAMETERS)
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("Fit for bending")
        layout = QtGui.QFormLayout(self.form)
        self.machine = combo(list_profiles("machines"), self.params.GetString("Machine", "tuneit-desktop"))
        self.material = combo(list_profiles("materials"), self.params.GetString("Material", "steel-3mm"))
        self.method = combo(list(METHODS), self.params.GetString("Method", "dp"))
        self.epsilon = QtGui.QDoubleSpinBox()
        self.epsilon.setRange(0.01, 50.0)
        self.epsilon.setDecimals(2)
        self.epsilon.setSuffix(" mm")
        self.epsilon.setValue(self.params.GetFloat("Epsilon", 0.6))
        layout.addRow("Machine", self.machine)
        layout.addRow("Material", self.material)
        layout.addRow("Fitting tolerance", self.epsilon)
        layout.addRow("Method", self.method)
        layout.addRow(QtGui.QLabel("%d wire(s) to fit" % len(selection)))

    def values(self):
        return {"machine": self.machine.currentText(), "material": self.material.currentText(),
                "eps": self.epsilon.value(), "method": self.method.currentText()}

    def accept(self):
        from ..features.fitted_wire import make_fitted_wire
        from ..features.operations import in_transaction
        values = self.values()
        self.params.SetString("Machine", values["machine"])
        self.params.SetString("Material", values["material"])
        self.params.SetString("Method", values["method"])
        self.params.SetFloat("Epsilon", values["eps"])
        doc = App.ActiveDocument

        def work(doc):
            made = [make_fitted_wire(obj, subs, **values) for obj, subs in self.selection]
            doc.recompute()
            broken = [o.Label for o in made if "Invalid" in o.State or "Error" in o.State]
            if broken:
                raise WireWBError("could not fit %s: see the report view" % ", ".join(broken))
            for obj in made:
                App.Console.PrintMessage(
                    "WireWorkbench: %s: %d segments (%d lines, %d arcs), mean error %.3f mm, max %.3f mm\n"
                    % (obj.Label, obj.Segments, obj.Lines, obj.Arcs, float(obj.MeanError), float(obj.MaxError)))
            return made
        try:
            in_transaction(doc, "Fit for bending", work)
        except WireWBError as exc:
            report_error("Fit for bending", str(exc))
            return False
        Gui.Control.closeDialog()
        return True

    def reject(self):
        Gui.Control.closeDialog()
        return True
