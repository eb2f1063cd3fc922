"""The workbench's commands.  Each runs its work in one transaction and aborts
it on a WireWBError, so a failed command leaves the document as it was."""
import FreeCAD as App
import FreeCADGui as Gui

from ..errors import WireWBError
from .dialogs import report_error
from .recording import record
from .view_providers import icon


def run_in_transaction(title, work):
    """Run work(doc) as one undoable step; a user error is shown and leaves the document as it was."""
    from ..features.operations import in_transaction
    doc = App.ActiveDocument
    if doc is None:
        report_error(title, "open or create a document first")
        return None
    try:
        return in_transaction(doc, title, work)
    except WireWBError as exc:
        report_error(title, str(exc), exc.details)
        return None


def selected(accept):
    """The selected objects for which accept(object) holds, in selection order."""
    return [o for o in Gui.Selection.getSelection() if accept(o)]


def only_one(objects):
    """The object when there is exactly one, else None (the command then says what to select)."""
    return objects[0] if len(objects) == 1 else None


def has_bend_program(obj):
    return bool(getattr(obj, "BendProgram", ""))


def made_by(doc, work, type_name):
    """Run work(); the objects of type type_name it added to doc, in order."""
    from ..features.base import is_type
    before = {o.Name for o in doc.Objects}
    work()
    return [o for o in doc.Objects if o.Name not in before and is_type(o, type_name)]


class BaseCommand:
    NAME = ""
    MENU = ""
    TIP = ""

    def GetResources(self):
        return {"Pixmap": icon(self.NAME), "MenuText": self.MENU, "ToolTip": self.TIP}

    def IsActive(self):
        return App.ActiveDocument is not None


class AddSlicePlane(BaseCommand):
    NAME = "WireWB_AddSlicePlane"
    MENU = "Add slice plane"
    TIP = "Add a plane through the selected mesh or solid; move it with its Placement"

    def Activated(self):
        from ..features.slice_plane import SlicePlane
        selection = Gui.Selection.getSelection()

        def work(doc):
            if not selection:
                raise WireWBError("select a mesh or a solid first")
            Gui.addModule("WireWorkbench.features.operations")
            planes = made_by(doc, lambda: record([
                "WireWorkbench.features.operations.add_slice_plane(App.ActiveDocument.getObject(%r))"
                % selection[0].Name, "App.ActiveDocument.recompute()"]), SlicePlane.TYPE)
            return planes[0]
        plane = run_in_transaction(self.MENU, work)
        if plane is not None:
            Gui.Selection.clearSelection()
            Gui.Selection.addSelection(plane)


class ExtractContours(BaseCommand):
    NAME = "WireWB_ExtractContours"
    MENU = "Extract contours"
    TIP = "One contour per loop of each selected plane's section, and their crossings"

    def Activated(self):
        from ..features.base import is_type
        from ..features.contour import Contour
        from ..features.operations import planes_of_source
        from ..features.slice_plane import SlicePlane
        selection = Gui.Selection.getSelection()

        def work(doc):
            planes = [o for o in selection if is_type(o, SlicePlane.TYPE)]
            if not planes and selection:   # the shape itself: all its planes
                planes = planes_of_source(doc, selection[0])
            if not planes:
                raise WireWBError("select slice planes (or the shape they cut); add one with 'Add slice plane'")
            Gui.addModule("WireWorkbench.features.operations")
            contours = made_by(doc, lambda: record([
                "WireWorkbench.features.operations.extract_contours([%s])"
                % ", ".join("App.ActiveDocument.getObject(%r)" % p.Name for p in planes)]), Contour.TYPE)
            for warning in contours[0].Sections.Warnings if contours else []:
                App.Console.PrintWarning("WireWorkbench: %s\n" % warning)
            App.Console.PrintMessage("WireWorkbench: %d contours, %d crossings\n"
                                     % (len(contours), contours[0].Sections.CrossingCount if contours else 0))
            return contours
        run_in_transaction(self.MENU, work)


class TaskPanelCommand(BaseCommand):
    """A command that opens a task panel on what is selected, or explains what to select."""
    EMPTY = ""

    def chosen(self):
        """What the panel works on, from the selection; empty when nothing fits."""
        raise NotImplementedError

    def panel(self, chosen):
        raise NotImplementedError

    def Activated(self):
        if Gui.Control.activeDialog():   # FreeCAD would refuse with a traceback
            report_error(self.MENU, "a task panel is open: press OK or Cancel in it first")
            return
        chosen = self.chosen()
        if not chosen:
            report_error(self.MENU, self.EMPTY)
            return
        try:
            panel = self.panel(chosen)
        except WireWBError as exc:   # e.g. a broken bend program or user profile
            report_error(self.MENU, str(exc))
            return
        Gui.Control.showDialog(panel)


class FitForBending(TaskPanelCommand):
    NAME = "WireWB_FitForBending"
    MENU = "Fit for bending"
    TIP = "Refit the selected wires, sketches, edges or contours with lines and arcs a bender can make"
    EMPTY = "select a wire, a sketch, some edges or a contour to fit"

    def chosen(self):
        return [(s.Object, [n for n in s.SubElementNames if n.startswith("Edge")])
                for s in Gui.Selection.getSelectionEx()]

    def panel(self, chosen):
        from .fit_panel import FitTaskPanel
        return FitTaskPanel(chosen)


class ExportMachineProgram(TaskPanelCommand):
    NAME = "WireWB_ExportMachineProgram"
    MENU = "Export machine program"
    TIP = "Write the selected fitted wires as G-code or the commands of a DIY wire bender"
    EMPTY = "select fitted wires (made with 'Fit for bending') to export"

    def chosen(self):
        return selected(has_bend_program)

    def panel(self, chosen):
        from .export_panel import ExportTaskPanel
        return ExportTaskPanel(chosen)


class SolveLayering(TaskPanelCommand):
    NAME = "WireWB_SolveLayering"
    MENU = "Solve layering and assembly"
    TIP = "Choose which wire lies on top at each crossing and a stable order to insert the wires"
    EMPTY = "select one Structure (made by 'Extract contours')"

    def chosen(self):
        from ..features.base import is_type
        from ..features.structure import Structure
        structures = selected(lambda o: is_type(o, Structure.TYPE))
        if not structures and App.ActiveDocument is not None:
            structures = [o for o in App.ActiveDocument.Objects if is_type(o, Structure.TYPE)]
        return only_one(structures)

    def panel(self, chosen):
        from .layering_panel import LayeringTaskPanel
        return LayeringTaskPanel(chosen)


class MakeWires(SolveLayering):
    NAME = "WireWB_MakeWires"
    MENU = "Make wires"
    TIP = ("Target shapes, preload and rest shapes of the layered wires (Miguel 4.3, 4.4): "
           "what the bender makes and whether it holds")

    def panel(self, chosen):
        from .wires_panel import WiresTaskPanel
        return WiresTaskPanel(chosen)


class SendToMachine(TaskPanelCommand):
    NAME = "WireWB_SendToMachine"
    MENU = "Send to machine"
    TIP = "Stream the selected fitted wire's program to a bender on a serial port, or dry-run it"
    EMPTY = "select one fitted wire (made with 'Fit for bending') to send"

    def chosen(self):
        return only_one(selected(has_bend_program))

    def panel(self, chosen):
        from .send_panel import SendTaskPanel
        return SendTaskPanel(chosen)


class PlanMachineBending(SendToMachine):
    """Works on one fitted wire, as Send to machine does."""
    NAME = "WireWB_PlanMachineBending"
    MENU = "Plan machine bending"
    TIP = "Simulate the machine bending the selected fitted wire and tune the fewest bend points"
    EMPTY = "select one fitted wire (made with 'Fit for bending') to plan"

    def panel(self, chosen):
        from .tune_panel import TuneTaskPanel
        return TuneTaskPanel(chosen)


class PlayMachineBending(TaskPanelCommand):
    NAME = "WireWB_PlayMachineBending"
    MENU = "Play machine bending"
    TIP = "Play the machine bending a tuned wire step by step, collisions marked"
    EMPTY = "select one tuned wire (made with 'Plan machine bending') to play"

    def chosen(self):
        from ..features.base import is_type
        from ..features.tuned_wire import TunedWire
        return only_one(selected(lambda o: is_type(o, TunedWire.TYPE)))

    def panel(self, chosen):
        from .playback_panel import PlaybackTaskPanel
        return PlaybackTaskPanel(chosen)


COMMANDS = [AddSlicePlane, ExtractContours, SolveLayering, MakeWires, FitForBending, PlanMachineBending,
            PlayMachineBending, ExportMachineProgram, SendToMachine]


def register():
    from .instructions_command import MakeInstructions
    for command in COMMANDS + [MakeInstructions]:
        Gui.addCommand(command.NAME, command())
    return [command.NAME for command in COMMANDS + [MakeInstructions]]
