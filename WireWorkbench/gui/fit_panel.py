"""Task panel of "Fit for bending": machine, material, epsilon and method.

The last values used are remembered in FreeCAD's parameters.  OK fits every
selected wire first, in the GUI thread in steps that let Qt paint the
progress bar and take a click on Stop (features.fitted_wire.prepare_fits;
the compiled fitter is loaded before, in a thread: widgets.in_background);
a failure or a Stop is reported and leaves the document untouched.  Then
the fitted wires are made (one per piece of a wire split at corners the
machine cannot bend) as one undoable step; Cancel closes the panel.
"""
import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui

from ..errors import WireWBError
from ..profiles import list_profiles
from ..tuneit import compiled_candidates
from ..tuneit.fitting import METHODS
from ..tuneit.segmentation import FitCancelled
from .dialogs import report_error
from .recording import python_of, record, recorded
from .widgets import combo, in_background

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
        self.progress_bar = QtGui.QProgressBar()
        self.progress_bar.setRange(0, 1000)
        self.progress_bar.setValue(0)
        self.stop_button = QtGui.QPushButton("Stop")
        self.stop_button.setEnabled(False)
        self.stop_button.clicked.connect(self.stop)
        layout.addRow(self.progress_bar, self.stop_button)
        self.stopped = False
        self.busy = False

    def stop(self):
        self.stopped = True

    def report_progress(self, done, count):
        """A fit's progress callback for wire ``done`` of ``count``: paints the
        bar, takes the clicks (Stop) and says whether to go on."""
        def show(fraction):
            self.progress_bar.setValue(int(1000 * (done + fraction) / count))
            QtGui.QApplication.processEvents()
            return not self.stopped
        return show

    def prepared(self, values):
        """[(object, subs, [(piece, FitResult)])] of the selection, or None after
        a failure or a Stop (reported)."""
        from ..features.fitted_wire import prepare_fits
        self.stopped, self.busy = False, True
        self.stop_button.setEnabled(True)
        try:
            self.progress_bar.setFormat("loading")   # the compiled fitter: 0.4 s, 2 s the first time on a machine
            in_background(compiled_candidates.available)
            self.progress_bar.setFormat("%p%")
            return [(obj, subs, prepare_fits(obj, subs, progress=self.report_progress(k, len(self.selection)),
                                             **values))
                    for k, (obj, subs) in enumerate(self.selection)]
        except FitCancelled:
            App.Console.PrintMessage("WireWorkbench: Fit for bending stopped; nothing was changed\n")
            return None
        except WireWBError as exc:
            report_error("Fit for bending", str(exc))
            return None
        finally:
            self.busy = False
            self.stop_button.setEnabled(False)
            self.progress_bar.setFormat("%p%")
            self.progress_bar.setValue(0)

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
        if self.busy:
            return False
        doc = App.ActiveDocument
        plans = self.prepared(values)
        if plans is None:
            return False

        def work(doc):
            made = [recorded("fitted", make_fitted_wire, obj, subs, piece=piece, **values)
                    for obj, subs, fits in plans for piece, _ in fits]
            record(["%s.recompute()" % python_of(doc)])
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
        if self.busy:   # Cancel while fitting stops the fit first
            self.stopped = True
            return False
        Gui.Control.closeDialog()
        return True
