"""Task panel of "Play machine bending": a slider and a Play button over a TunedWire's steps.

Moving the slider sets the wire's PlaybackStep (the machine body and the wire
made so far before that step, in the machine frame; just after a bend, the pin and
the wire where the pin takes them furthest, unless unticked); Play advances it on a
timer.  Closing the panel returns the wire to its tuned-beside-target view.
"""
import FreeCADGui as Gui
from PySide import QtCore, QtGui

from ..features.tuned_wire import shows_overshoot
from .widgets import combo

INTERVAL_MS = 300


class PlaybackTaskPanel:
    def __init__(self, tuned):
        self.tuned = tuned
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("Play machine bending")
        layout = QtGui.QFormLayout(self.form)
        self.program = combo(["machine", "design"], tuned.PlaybackProgram)
        self.program.currentIndexChanged.connect(self.show_step)
        self.slider = QtGui.QSlider(QtCore.Qt.Horizontal)
        self.slider.setRange(0, tuned.PlaybackSteps)
        self.slider.valueChanged.connect(self.show_step)
        self.overshoot = QtGui.QCheckBox("Just after a bend, show the pin at its furthest (springback overshoot)")
        self.overshoot.setChecked(tuned.PlaybackOvershoot)
        self.overshoot.toggled.connect(self.show_step)
        self.play = QtGui.QPushButton("Play")
        self.play.clicked.connect(self.toggle)
        self.status = QtGui.QLabel("")
        self.status.setWordWrap(True)
        layout.addRow("Program", self.program)
        layout.addRow("Step", self.slider)
        layout.addRow(self.overshoot)
        layout.addRow(self.play)
        layout.addRow(self.status)
        self.timer = QtCore.QTimer()
        self.timer.setInterval(INTERVAL_MS)
        self.timer.timeout.connect(self.advance)

    def show_step(self, *_):
        tuned = self.tuned
        tuned.PlaybackProgram = self.program.currentText()
        tuned.PlaybackStep = self.slider.value()
        tuned.PlaybackOvershoot = self.overshoot.isChecked()
        tuned.Document.recompute()
        step = self.slider.value()
        collision = tuned.PlaybackCollision
        pose = tuned.PlaybackPose if shows_overshoot(tuned) else ""
        self.status.setText("step %d of %d%s%s" % (step, tuned.PlaybackSteps, "; " + pose if pose else "",
                                                    "; first collision: " + collision if collision else
                                                    "; no collision"))

    def advance(self):
        if self.slider.value() >= self.slider.maximum():
            self.toggle()
            return
        self.slider.setValue(self.slider.value() + 1)

    def toggle(self):
        if self.timer.isActive():
            self.timer.stop()
            self.play.setText("Play")
        else:
            if self.slider.value() >= self.slider.maximum():
                self.slider.setValue(0)
            self.timer.start()
            self.play.setText("Pause")

    def finish(self):
        self.timer.stop()
        self.tuned.PlaybackStep = 0
        self.tuned.Document.recompute()
        Gui.Control.closeDialog()
        return True

    accept = finish
    reject = finish

    def getStandardButtons(self):
        return int(QtGui.QDialogButtonBox.Close)
