"""Task panel of "Send to machine": port, machine, resume step, dry run; a progress bar,
Pause / Resume / Abort while the job runs.

The job runs in a worker thread (fabrication.serial_link.send) so the GUI stays
responsive; a timer copies its progress to the bar and asks the operator, in
the GUI thread, whenever the machine waits for the wire to be cut or reloaded.
"""
import threading

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

from ..errors import WireWBError
from ..fabrication import serial_link
from ..fabrication.serial_link import journal
from ..profiles import list_profiles
from .dialogs import report_error
from .widgets import combo

PARAMETERS = "User parameter:BaseApp/Preferences/Mod/WireWorkbench/Send"


class SendTaskPanel:
    def __init__(self, obj):
        from ..features.machine_export import bend_program_of
        self.obj = obj
        self.program = bend_program_of(obj)
        self.params = App.ParamGet(PARAMETERS)
        self.control = None
        self.worker = None
        self.progress_seen = None
        self.outcome = None
        self.error = None
        self.operator_question = None
        self.operator_answer = threading.Event()
        self.operator_go_on = False
        self.checked_start = None        # start step the operator chose after looking at the wire
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("Send to machine")
        layout = QtGui.QFormLayout(self.form)
        try:   # the machine `wirewb send` would choose (exporters.machine_choice)
            chosen = serial_link.send_machine(self.program)[0].name
        except WireWBError:
            chosen = self.program.machine   # a profile that does not load: the user picks one
        self.machine = combo(list_profiles("machines"), chosen)
        self.port = combo([], editable=True)
        refresh = QtGui.QToolButton()
        refresh.setText("Scan")
        refresh.setToolTip("List the serial ports again")
        refresh.clicked.connect(self.list_ports)
        port_row = QtGui.QHBoxLayout()
        port_row.addWidget(self.port, 1)
        port_row.addWidget(refresh)
        self.resume_from = QtGui.QSpinBox()
        self.resume_from.setRange(0, len(self.program.steps) - 1)
        self.dry_run = QtGui.QCheckBox("Dry run (simulate, send nothing)")
        self.dry_run.setChecked(self.params.GetBool("DryRun", True))
        self.progress = QtGui.QProgressBar()
        self.progress.setRange(0, max(1, len(self.program.steps)))
        self.status = QtGui.QLabel("%s: %d steps" % (obj.Label, len(self.program.steps)))
        self.status.setWordWrap(True)
        self.status.setSizePolicy(QtGui.QSizePolicy.Ignored, QtGui.QSizePolicy.Preferred)
        buttons = QtGui.QHBoxLayout()
        for text, request in (("Pause", "pause"), ("Resume", "resume"), ("Abort", "abort")):
            button = QtGui.QToolButton()
            button.setText(text)
            button.clicked.connect(lambda checked=False, r=request: self.request(r))
            buttons.addWidget(button)
        layout.addRow("Machine", self.machine)
        layout.addRow("Port", port_row)
        layout.addRow("Start at step", self.resume_from)
        layout.addRow(self.dry_run)
        layout.addRow(self.progress)
        layout.addRow(self.status)
        layout.addRow(buttons)
        self.list_ports()
        self.timer = QtCore.QTimer()
        self.timer.timeout.connect(self.poll)

    def list_ports(self):
        current = self.port.currentText() or self.params.GetString("Port", "")
        self.port.clear()
        self.port.addItems([device for device, _, _ in serial_link.list_ports()])
        self.port.setEditText(current)

    def request(self, what):
        if self.control is not None:
            self.control.request(what)

    def running(self):
        return self.worker is not None and self.worker.is_alive()

    def on_progress(self, progress):   # worker thread: only store it
        self.progress_seen = progress

    def ask_operator(self, message):   # worker thread: wait for the GUI thread's answer
        self.operator_answer.clear()
        self.operator_question = message
        self.operator_answer.wait()
        return self.operator_go_on

    def work(self, machine, port, start):
        try:
            self.outcome = serial_link.send(self.program, machine, port, start_step=start,
                                            on_progress=self.on_progress, operator=self.ask_operator,
                                            control=self.control, checked=start == self.checked_start)
        except WireWBError as exc:
            self.error = str(exc)

    def accept(self):
        if self.running():
            return False
        machine, start = self.machine.currentText(), self.resume_from.value()
        self.params.SetBool("DryRun", self.dry_run.isChecked())
        if self.dry_run.isChecked():
            try:
                outcome, report = serial_link.dry_run(self.program, machine, start_step=start,
                                                      on_progress=self.on_progress)
            except WireWBError as exc:
                report_error("Send to machine", str(exc))
                return False
            self.show_progress()
            self.status.setText(outcome.message)
            App.Console.PrintMessage("WireWorkbench: %s\n" % outcome.message)
            return False   # stay open: the user may now send for real
        port = self.port.currentText().strip()
        if not port:
            report_error("Send to machine", "choose the port the machine is on (Refresh lists them)")
            return False
        self.params.SetString("Port", port)
        last = journal.load(self.program, machine)
        if last and last["uncertain"] and start not in (0, self.checked_start):
            start = self.ask_where_to_resume(last["last_step"], last["uncertain"])
            if start is None:
                return False
            self.resume_from.setValue(start)
        self.outcome, self.error, self.progress_seen = None, None, None
        self.control = serial_link.Control()
        self.worker = threading.Thread(target=self.work, args=(machine, port, start), daemon=True)
        self.status.setText("connecting to %s ..." % port)
        self.worker.start()
        self.timer.start(100)
        return False

    def show_progress(self):
        progress = self.progress_seen
        if progress is not None:
            self.progress.setValue(progress.last_step + 1)
            self.status.setText("step %d of %d, line %d of %d: %s"
                                % (progress.last_step + 1, progress.total_steps, progress.lines_done,
                                   progress.total_lines, progress.state))

    def poll(self):
        self.show_progress()
        if self.operator_question:
            question, self.operator_question = self.operator_question, None
            answer = QtGui.QMessageBox.question(self.form, "Send to machine", question + "\n\nContinue?",
                                                QtGui.QMessageBox.Yes | QtGui.QMessageBox.No)
            self.operator_go_on = answer == QtGui.QMessageBox.Yes
            self.operator_answer.set()
        if self.running():
            return
        self.timer.stop()
        if self.error:
            report_error("Send to machine", self.error)
            return
        message = self.outcome.message
        App.Console.PrintMessage("WireWorkbench: %s\n" % message)
        if self.outcome.resume_from is not None:
            start = self.outcome.resume_from
            if self.outcome.uncertain_steps:
                start = self.ask_where_to_resume(self.outcome.last_step, self.outcome.uncertain_steps)
            if start is not None:
                self.resume_from.setValue(start)
                message += " (start at step %d to resume)" % start
        self.status.setText(message)

    def ask_where_to_resume(self, last_confirmed, uncertain):
        """The operator looks at the wire and names the last step made; None if they do not answer."""
        candidates = [last_confirmed] + list(uncertain)
        labels = ["step %d (the last one confirmed)" % last_confirmed] + ["step %d" % step for step in uncertain]
        question = ("The job stopped with step%s %s sent but not confirmed: the machine may have made %s.\n"
                    "Look at the wire. Which is the last step it made?"
                    % ("s" if len(uncertain) > 1 else "", ", ".join(map(str, uncertain)),
                       "them" if len(uncertain) > 1 else "it"))
        label, ok = QtGui.QInputDialog.getItem(self.form, "Send to machine", question, labels, 0, False)
        if not ok:
            return None
        self.checked_start = candidates[labels.index(label)] + 1
        return self.checked_start

    def reject(self):
        if self.running():
            self.request("abort")
            return False
        Gui.Control.closeDialog()
        return True
