"""Task panel of "Plan machine bending": machine, beam width, omega, seed, progress and Stop.

OK runs the search with a progress bar (the GUI stays live: events are
processed at every bend); Stop cancels it and the document is left as it
was.  The values are remembered in FreeCAD's parameters.
"""
import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui

from ..errors import WireWBError
from .dialogs import report_error
from .recording import recorded
from .widgets import combo

PARAMETERS = "User parameter:BaseApp/Preferences/Mod/WireWorkbench/Tune"


class TuneTaskPanel:
    def __init__(self, fitted):
        from ..features.tuned_wire import simulated_machines
        self.fitted = fitted
        self.params = App.ParamGet(PARAMETERS)
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("Plan machine bending")
        layout = QtGui.QFormLayout(self.form)
        self.machine = combo(simulated_machines(), self.params.GetString("Machine", "tuneit-desktop"))
        self.beam = QtGui.QSpinBox()
        self.beam.setRange(1, 50)
        self.beam.setValue(self.params.GetInt("Beam", 5))
        self.omega = QtGui.QDoubleSpinBox()
        self.omega.setRange(0.0, 1.0)
        self.omega.setSingleStep(0.05)
        self.omega.setValue(self.params.GetFloat("Omega", 0.3))
        self.seed = QtGui.QSpinBox()
        self.seed.setRange(0, 2 ** 31 - 1)
        self.seed.setValue(self.params.GetInt("Seed", 0))
        self.progress = QtGui.QProgressBar()
        self.progress.setRange(0, 100)
        self.stop = QtGui.QPushButton("Stop")
        self.stop.setEnabled(False)
        self.stop.clicked.connect(self.request_stop)
        self.status = QtGui.QLabel("%s: press OK to plan" % fitted.Label)
        self.status.setWordWrap(True)
        for label, widget in (("Machine", self.machine), ("Beam width", self.beam),
                              ("Omega", self.omega), ("Seed", self.seed),
                              ("Progress", self.progress)):
            layout.addRow(label, widget)
        layout.addRow(self.stop)
        layout.addRow(self.status)
        self.stopping = False
        self.made = None

    def request_stop(self):
        self.stopping = True

    def on_progress(self, fraction):
        self.progress.setValue(int(round(100 * fraction)))
        QtGui.QApplication.processEvents()
        return not self.stopping

    def accept(self):
        from ..features.operations import in_transaction
        from ..features.tuned_wire import make_tuned_wire
        values = {"machine": self.machine.currentText(), "beam": self.beam.value(),
                  "omega": self.omega.value(), "seed": self.seed.value()}
        self.params.SetString("Machine", values["machine"])
        self.params.SetInt("Beam", values["beam"])
        self.params.SetFloat("Omega", values["omega"])
        self.params.SetInt("Seed", values["seed"])
        self.stopping = False
        self.stop.setEnabled(True)
        self.status.setText("planning ...")

        def work(doc):
            made = recorded("tuned", make_tuned_wire, self.fitted, progress=self.on_progress, **values)
            doc.recompute()
            return made
        try:
            self.made = in_transaction(self.fitted.Document, "Plan machine bending", work)
        except WireWBError as exc:
            self.stop.setEnabled(False)
            self.status.setText(str(exc))
            report_error("Plan machine bending", str(exc))
            return False
        self.stop.setEnabled(False)
        App.Console.PrintMessage("WireWorkbench: %s: %d tuned points, collision-free %s\n"
                                 % (self.made.Label, self.made.TunedCount, self.made.CollisionFree))
        Gui.Control.closeDialog()
        return True

    def reject(self):
        self.stopping = True
        Gui.Control.closeDialog()
        return True
