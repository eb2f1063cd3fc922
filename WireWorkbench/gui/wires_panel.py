"""Task panel of "Make wires": machine and torque fraction; target shapes, preload, rest shapes,
and the machine-bending check of `wirewb planar` (the Wires group's Report says per wire).

The work runs with a progress bar; Stop (or Cancel) interrupts it between two
wires and keeps the document as it was.  OK commits the result as one
undoable step.  The cut of each closed wire is the CutArcLength property of
its rest shape: edit it and make the wires again.
"""
import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui

from ..errors import WireWBError
from ..planar.forces import DEFAULT_TORQUE_FRACTION
from ..profiles import list_profiles
from .dialogs import report_error
from .recording import recorded
from .layering_panel import LayeringTaskPanel
from .widgets import combo

PARAMETERS = "User parameter:BaseApp/Preferences/Mod/WireWorkbench/Wires"


class WiresTaskPanel(LayeringTaskPanel):
    """The layering panel's progress, Stop and Cancel, with the wires' own options."""

    def __init__(self, structure_group):
        layout = self.start_form(structure_group, PARAMETERS, "Make wires")
        self.machine = combo(list_profiles("machines"), self.params.GetString("Machine", "diwire"))
        self.fraction = QtGui.QDoubleSpinBox()
        self.fraction.setRange(0.05, 1.0)
        self.fraction.setSingleStep(0.05)
        self.fraction.setValue(self.params.GetFloat("TorqueFraction", DEFAULT_TORQUE_FRACTION))
        layout.addRow("Machine", self.machine)
        layout.addRow("Torque (share of the plastic limit)", self.fraction)
        self.add_progress(layout, "target shapes, preload and rest shapes of the layered wires, then each "
                                  "wire played on the machine (made as designed, or the points to tune)")

    def accept(self):
        if self.running:
            return False
        from ..features.operations import in_transaction
        from ..features.wire_shapes import make_wires_in_document
        machine, fraction = self.machine.currentText(), self.fraction.value()
        self.params.SetString("Machine", machine)
        self.params.SetFloat("TorqueFraction", fraction)
        self.cancel_requested, self.running = False, True
        try:
            wires = in_transaction(self.structure.Document, "Make wires",
                                   lambda doc: recorded("wires", make_wires_in_document, self.structure,
                                                        machine, fraction, progress=self.report_progress))
        except WireWBError as exc:
            report_error("Make wires", str(exc))
            return False
        finally:
            self.running = False
        for line in wires.Report:
            App.Console.PrintMessage("WireWorkbench: %s\n" % line)
        Gui.Control.closeDialog()
        return True
