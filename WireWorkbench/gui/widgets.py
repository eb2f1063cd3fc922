"""Small widgets shared by the task panels, sized for FreeCAD's narrow task view."""
import threading

import FreeCADGui as Gui
from PySide import QtGui


def in_background(function):
    """function() run in a worker thread while the GUI thread keeps painting and taking clicks:
    for work with no progress of its own to report (loading the compiled fitter)."""
    outcome = []

    def run():
        try:
            outcome.append((True, function()))
        except BaseException as exc:   # raised again in the GUI thread, where the panel reports it
            outcome.append((False, exc))
    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    while worker.is_alive():
        QtGui.QApplication.processEvents()
        worker.join(0.02)
    done, value = outcome[0]
    if not done:
        raise value
    return value


def combo(values, current=None, editable=False):
    """A combo box of values with `current` chosen, that shrinks to the task view's width."""
    box = QtGui.QComboBox()
    box.setEditable(editable)
    box.addItems(list(values))
    box.setSizeAdjustPolicy(QtGui.QComboBox.AdjustToMinimumContentsLengthWithIcon)
    box.setMinimumContentsLength(8)
    if current in values:
        box.setCurrentIndex(list(values).index(current))
    return box


class StoppableWork:
    """A task panel whose work runs in the GUI thread with a progress bar and Stop: the work
    calls report_progress, which keeps Stop and Cancel pressable and says whether to go on."""
    running = False
    cancel_requested = False

    def add_progress(self, layout, text):
        """Status line, then progress bar and Stop, under the options (a long status wraps on
        its own row instead of pushing Stop out of the narrow task view)."""
        self.progress = QtGui.QProgressBar()
        self.progress.setRange(0, 1000)
        self.status = QtGui.QLabel(text)
        self.status.setWordWrap(True)
        stop = QtGui.QPushButton("Stop")
        stop.clicked.connect(self.request_cancel)
        layout.addRow(self.status)
        layout.addRow(self.progress, stop)

    def request_cancel(self):
        self.cancel_requested = True

    def report_progress(self, fraction, message):
        self.progress.setValue(int(1000 * max(0.0, min(1.0, fraction))))
        self.status.setText(message)
        QtGui.QApplication.processEvents()   # lets the Stop and Cancel buttons be pressed
        return not self.cancel_requested

    def reject(self):
        if self.running:   # Cancel while the work runs stops it first
            self.cancel_requested = True
            return False
        Gui.Control.closeDialog()
        return True
