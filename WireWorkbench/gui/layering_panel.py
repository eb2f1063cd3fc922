"""Task panel of "Solve layering and assembly": material, friction, search budget.

The search runs with a progress bar; Cancel (or Stop) interrupts it between
two nodes and keeps the document as it was.  OK commits the result as one
undoable step.
"""
import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui

from ..errors import WireWBError
from ..features.structure import included_contours
from ..profiles import list_profiles, load_material
from .dialogs import report_error
from .recording import recorded
from .widgets import StoppableWork, combo

PARAMETERS = "User parameter:BaseApp/Preferences/Mod/WireWorkbench/Layering"


class LayeringTaskPanel(StoppableWork):
    def __init__(self, structure_group):
        layout = self.start_form(structure_group, PARAMETERS, "Solve layering and assembly")
        self.material = combo(list_profiles("materials"), self.params.GetString("Material", "steel-3mm"))
        self.friction = QtGui.QDoubleSpinBox()
        self.friction.setRange(0.0, 2.0)
        self.friction.setDecimals(3)
        self.friction.setSingleStep(0.01)
        self.max_lps = QtGui.QSpinBox()
        self.max_lps.setRange(100, 10000000)
        self.max_lps.setValue(self.params.GetInt("MaxLPs", 20000))
        self.largest_stable = QtGui.QCheckBox("Largest stable subset")   # short: the task view is narrow
        self.largest_stable.setChecked(self.params.GetBool("LargestStable", False))
        self.largest_stable.setToolTip("If no order holds every contour, layer the largest stable subset; "
                                       "the contours it leaves out are set to Included = false "
                                       "(drawn dimmed); undo brings them back")
        layout.addRow("Material", self.material)
        layout.addRow("Friction coefficient", self.friction)
        layout.addRow("LPs per bound level", self.max_lps)
        layout.addRow(self.largest_stable)
        self.add_progress(layout, "%d contours, %d crossings" % (len(included_contours(structure_group)),
                                                               structure_group.CrossingCount))
        self.material.currentIndexChanged.connect(self.material_changed)
        self.material_changed()

    def start_form(self, structure_group, parameters, title):
        """The panel's state and an empty form; returns its layout."""
        self.structure = structure_group
        self.params = App.ParamGet(parameters)
        self.cancel_requested = False
        self.running = False
        self.form = QtGui.QWidget()
        self.form.setWindowTitle(title)
        layout = QtGui.QFormLayout(self.form)
        layout.setRowWrapPolicy(QtGui.QFormLayout.WrapLongRows)   # long labels put their field below
        return layout

    def material_changed(self, *_):
        self.friction.setValue(load_material(self.material.currentText()).friction)

    def accept(self):
        if self.running:
            return False
        from ..features.operations import in_transaction, solve_layering_in_document
        material = self.material.currentText()
        self.params.SetString("Material", material)
        self.params.SetInt("MaxLPs", self.max_lps.value())
        self.params.SetBool("LargestStable", self.largest_stable.isChecked())
        self.cancel_requested, self.running = False, True
        try:
            assembly = in_transaction(self.structure.Document, "Solve layering and assembly",
                                      lambda doc: recorded(
                                          "assembly", solve_layering_in_document, self.structure, material,
                                          self.friction.value(), max_lps=self.max_lps.value(),
                                          largest_stable=self.largest_stable.isChecked(),
                                          progress=self.report_progress))
        except WireWBError as exc:   # the document is as it was: close, as Cancel would
            report_error("Solve layering and assembly", str(exc), exc.details)
            Gui.Control.closeDialog()
            return True
        finally:
            self.running = False
        from .view_providers import color_crossing
        for crossing in self.structure.Group:
            color_crossing(crossing)
        for line in assembly.Report:
            App.Console.PrintMessage("WireWorkbench: %s\n" % line)
        Gui.Control.closeDialog()
        return True
