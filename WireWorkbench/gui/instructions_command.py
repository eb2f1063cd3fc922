""""Make instructions": the assembly booklet of the active design, or the human-bending sheet
of the selected wire when its bend program has tuned points, as TechDraw pages in the
document (one undoable step) and as a PDF, with a progress bar and Stop."""
import os

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui

from ..errors import WireWBError
from .commands import TaskPanelCommand
from .dialogs import report_error
from .recording import recorded
from .widgets import StoppableWork, combo

PARAMETERS = "User parameter:BaseApp/Preferences/Mod/WireWorkbench/Instructions"


class MakeInstructions(TaskPanelCommand):
    NAME = "WireWB_MakeInstructions"
    MENU = "Make instructions"
    TIP = ("Printable instructions as TechDraw pages and a PDF: the assembly booklet of the solved "
           "design, or the human-bending sheet of the selected tuned wire")
    EMPTY = ("solve the layering and assembly first (the document has no Assembly), or select a "
             "wire whose bend program has tuned points")

    def chosen(self):
        """("human bending", wire) for a selected tuned wire, else ("assembly", document)."""
        from ..features.assembly import Assembly
        from ..features.base import is_type
        from ..features.instructions import tuned_program
        tuned = [o for o in Gui.Selection.getSelection() if tuned_program(o) is not None]
        if tuned:
            return ("human bending", tuned[0])
        doc = App.ActiveDocument
        if doc is not None and any(is_type(o, Assembly.TYPE) for o in doc.Objects):
            return ("assembly", doc)
        return None

    def panel(self, chosen):
        return InstructionsTaskPanel(*chosen)


def default_pdf_path(doc, suffix):
    if doc.FileName:
        return os.path.splitext(doc.FileName)[0] + "-%s.pdf" % suffix
    return os.path.join(os.path.expanduser("~"), "%s-%s.pdf" % (doc.Name, suffix))


class InstructionsTaskPanel(StoppableWork):
    def __init__(self, kind, target):
        from ..instructions.page import PAPERS
        self.kind, self.target = kind, target
        self.doc = target if kind == "assembly" else target.Document
        self.params = App.ParamGet(PARAMETERS)
        self.cancel_requested = self.running = False
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("Make instructions: %s" % kind)
        layout = QtGui.QFormLayout(self.form)
        self.paper = combo(sorted(PAPERS), self.params.GetString("Paper", "a4"))
        self.pdf_path = QtGui.QLineEdit(default_pdf_path(
            self.doc, "assembly" if kind == "assembly" else "human-bending-%s" % target.Name))
        browse = QtGui.QPushButton("Browse...")
        browse.clicked.connect(self.browse)
        layout.addRow("Paper", self.paper)
        layout.addRow("PDF file", self.pdf_path)
        layout.addRow("", browse)
        self.add_progress(layout, "TechDraw pages go into the document; the PDF next to it")

    def browse(self):
        path, _ = QtGui.QFileDialog.getSaveFileName(self.form, "Instructions PDF", self.pdf_path.text(),
                                                    "PDF (*.pdf)")
        if path:
            self.pdf_path.setText(path)

    def accept(self):
        if self.running:
            return False
        from ..features.instructions import make_human_bending, make_instructions
        from ..features.operations import in_transaction
        paper, path = self.paper.currentText(), self.pdf_path.text().strip()
        self.params.SetString("Paper", paper)
        self.cancel_requested, self.running = False, True
        try:
            if not path.lower().endswith(".pdf"):
                raise WireWBError("the PDF file must end in .pdf, got '%s'" % path)
            if not os.path.isdir(os.path.dirname(os.path.abspath(path))):
                raise WireWBError("the folder of %s does not exist" % path)
            make, target = ((make_instructions, self.doc) if self.kind == "assembly"
                            else (make_human_bending, self.target))
            pages, _ = in_transaction(self.doc, "Make instructions", lambda doc: recorded(
                "instructions", make, target, paper, pdf=path, progress=self.report_progress))
        except WireWBError as exc:
            report_error("Make instructions", str(exc))
            return False
        finally:
            self.running = False
        App.Console.PrintMessage("WireWorkbench: %d instruction pages in the document and %s\n"
                                 % (len(pages), path))
        Gui.Control.closeDialog()
        return True
