"""The sending logic as pure state machines: replies and clock ticks in, bytes out.

Nothing here opens a port, sleeps or reads a clock; the driver in ``sender``
feeds each received line to ``receive(text, now)``, calls ``tick(now)``
regularly, writes whatever ``take_output()`` returns and stops when
``outcome`` is set.  That keeps every protocol rule testable without a port.

GrblStreamer follows the Grbl v1.1 interface documentation (grbl/grbl,
doc/markdown/interface.md): soft reset (Ctrl-X) only when the status report
shows no motion, then the welcome banner "Grbl 1.1h ['$' for help]"; ``$I``
for the build info (``[VER:1.1h.20190825:<build info>]``, the string set with
``$I=``) to check that the controller is the machine the program is for, when
the profile names one; ``$$`` for the settings (``$110=500.000`` lines), checked
by ``check_settings`` (report -> refusals, notes) before the first line;
streaming by send-response (one line in flight) or by character counting
(lines in flight fit the 128-byte receive buffer); ``ok`` and ``error:N``
answer lines in order; ``ALARM:N`` and a banner in mid-job (the controller
reset) stop the job; ``?`` status reports at most 5 Hz (the documented
ceiling) also prove the link alive; ``!`` feed hold, ``~`` cycle start.

LineStreamer drives the DIY firmwares, which have no flow control: one line
at a time, waiting for the firmware's acknowledgement where it prints one, and
for the motion's expected duration where it does not; completion that rests
on timing alone is reported as not confirmed.
"""
import re
from collections import deque
from dataclasses import dataclass

RESET, HOLD, CYCLE_START, STATUS = b"\x18", b"!", b"~", b"?"
GRBL_RX_BUFFER = 128
MOVING = ("Run", "Jog", "Home", "Hold:1")   # Hold:1 = still decelerating

# The Grbl v1.1 error codes a bend program can meet, and its alarm codes
# (doc/csv/error_codes_en_US.csv, alarm_codes_en_US.csv); others are reported by number
GRBL_ERRORS = {
    1: "G-code words consist of a letter and a value. Letter was not found.",
    2: "Numeric value format is not valid or missing an expected value.",
    3: "Grbl '$' system command was not recognized or supported.",
    9: "G-code locked out during alarm or jog state.",
    11: "Max characters per line exceeded. Line was not processed and executed.",
    15: "Jog target exceeds machine travel.",
    20: "Unsupported or invalid g-code command found in block.",
    22: "Feed rate has not yet been set or is undefined.",
    33: "Motion command target is invalid.",
}
GRBL_ALARMS = {
    1: "Hard limit triggered. Machine position is likely lost due to sudden and immediate halt.",
    2: "G-code motion target exceeds machine travel.",
    3: "Reset while in motion. Grbl cannot guarantee position.",
    4: "Probe fail.",
    5: "Probe fail.",
    6: "Homing fail. Reset during active homing cycle.",
    7: "Homing fail. Safety door was opened during active homing cycle.",
    8: "Homing fail. Cycle failed to clear limit switch when pulling off.",
    9: "Homing fail. Could not find limit switch within search distance.",
}


@dataclass(frozen=True)
class Progress:
    last_step: int      # last step known to be made (-1: none yet)
    total_steps: int
    lines_done: int
    total_lines: int
    state: str          # the controller's state, or the sender's phase


@dataclass(frozen=True)
class Outcome:
    status: str          # "done", "fault", "aborted", or "refused" (nothing was sent)
    message: str
    last_step: int       # last step known to be made (-1: none)
    resume_from: object  # step to pass to --resume-from if no uncertain step was made; None: nothing left
    confirmed: bool      # the controller confirmed completion (False: timing only)
    uncertain_steps: tuple = ()   # steps sent but not confirmed: the machine may have made them


def resume_advice(last_step, uncertain_steps):
    """How to resume after a fault: the operator decides wherever a step may have been made."""
    if not uncertain_steps:
        return "resume with --resume-from %d" % (last_step + 1)
    first, last = uncertain_steps[0], uncertain_steps[-1]
    if first == last:
        return ("look at the wire: if step %d was not made, resume with --resume-from %d --checked; "
                "if it was, with --resume-from %d --checked" % (first, first, first + 1))
    return ("look at the wire to find the last step the machine made (between %d and %d) and resume "
            "with --resume-from that step + 1 and --checked" % (first - 1, last))


class _Streamer:
    """Bookkeeping shared by the protocols: output, progress, confirmed steps."""

    CONFIRMED_STEPS_ONLY = True   # a step counts as made only on a reply that says it is done

    def __init__(self, lines, total_steps, start_step, on_progress=None):
        self.lines = list(lines)
        self.total_steps = total_steps
        self.last_step = start_step - 1
        self.lines_done = 0
        self.timed_only = False          # some step is "made" by timing, not by a reply
        self.needs_operator = ""         # message while the operator must act
        self.outcome = None
        self.state = "connecting"
        self.on_progress = on_progress or (lambda progress: None)
        self._output = bytearray()
        self._accepted = []              # lines carried out or accepted beyond the last made step

    def take_output(self):
        data, self._output = bytes(self._output), bytearray()
        return data

    def _write(self, data):
        self._output += data

    def _line_done(self, index, confirmed):
        self.lines_done = max(self.lines_done, index + 1)
        line = self.lines[index]
        last_of_step = index + 1 == len(self.lines) or self.lines[index + 1].step != line.step
        if line.step >= 0 and last_of_step and (confirmed or not self.CONFIRMED_STEPS_ONLY):
            self.last_step = line.step
            self.timed_only = self.timed_only or not confirmed
            self._accepted = [i for i in self._accepted if self.lines[i].step > line.step]
        elif line.step > self.last_step:
            self._accepted.append(index)
        self._report()

    def _unanswered(self):
        """Indices of lines written to the port that no reply has answered yet."""
        return []

    def _report(self):
        self.on_progress(Progress(self.last_step, self.total_steps, self.lines_done,
                                  len(self.lines), self.state))

    def _finish(self, status, message, confirmed=True):
        if self.outcome is not None:
            return
        resume = self.last_step + 1 if self.last_step + 1 < self.total_steps else None
        uncertain = ()
        if status not in ("done", "refused"):
            message += self._uncertainty(self._accepted, self._unanswered())
            uncertain = tuple(sorted({self.lines[i].step for i in self._accepted + self._unanswered()
                                      if self.lines[i].step > self.last_step}))
            if resume is not None:
                message += "; " + resume_advice(self.last_step, uncertain)
        self.outcome = Outcome(status, message, self.last_step, resume if status != "done" else None,
                               confirmed and not self.timed_only, uncertain)
        self.state = status
        self._report()

    def _uncertainty(self, accepted, unanswered):
        """What the machine may have done beyond the last confirmed step, said line by line."""
        text = ""
        by_step = {}
        for index in accepted:
            by_step.setdefault(self.lines[index].step, []).append(index)
        for step, indices in sorted(by_step.items()):
            text += ("; step %d may be partly made (%d of its lines were carried out or accepted)"
                     % (step, len(indices)))
        unanswered = [i for i in unanswered if self.lines[i].step >= 0]
        if unanswered:
            shown = ", ".join("line %d '%s' (step %d)" % (i + 1, self.lines[i].text, self.lines[i].step)
                              for i in unanswered[:3])
            more = " and %d more" % (len(unanswered) - 3) if len(unanswered) > 3 else ""
            text += ("; %s%s %s sent but never answered: the machine may have carried %s out"
                     % (shown, more, "was" if len(unanswered) == 1 else "were",
                        "it" if len(unanswered) == 1 else "them"))
        return text


class GrblStreamer(_Streamer):
    """Grbl v1.1: reset, banner, identity, stream with ok/error accounting, poll, hold, resume."""

    def __init__(self, lines, total_steps, start_step=0, character_counting=False,
                 rx_buffer=GRBL_RX_BUFFER, build_info="", poll_interval=0.2, probe_timeout=0.5,
                 banner_timeout=3.0, reply_timeout=2.0, silence_timeout=2.0, on_progress=None,
                 check_settings=None):
        super().__init__(lines, total_steps, start_step, on_progress)
        self.check_settings = check_settings
        self.settings_notes = []          # settings that slow the job without spoiling it
        self._settings_report = []
        self.character_counting = character_counting
        self.capacity = rx_buffer - 1     # a ring buffer of 128 bytes holds 127
        self.build_info = build_info
        self.poll_interval = max(poll_interval, 0.2)   # never faster than 5 Hz
        self.probe_timeout, self.banner_timeout = probe_timeout, banner_timeout
        self.reply_timeout, self.silence_timeout = reply_timeout, silence_timeout
        self.phase = "probe"
        self.controller_info = ""
        self.user_paused = False
        self._inflight = deque()          # (line index, bytes) sent, not yet answered
        self._next = 0
        self._deadline = 0.0
        self._last_poll = -1e9
        self._last_heard = 0.0
        self._polls_sent = 0
        self._drained_after_poll = None   # polls sent when the last line was answered
        self._stop_outcome = None         # (status, message) once a stop is under way
        self._released = False            # operator resumed; waiting for the M0's ok

    # -- inputs ------------------------------------------------------------------------
    def start(self, now):
        self._last_heard = now
        self._phase("probe", now, self.probe_timeout)
        self._poll()

    def _poll(self):
        self._polls_sent += 1
        self._write(STATUS)

    def receive(self, text, now):
        self._last_heard = now
        text = text.strip()
        if not text:
            return
        if text.startswith("<") and text.endswith(">"):
            self._status(text[1:-1].split("|")[0], now)
        elif text.startswith("Grbl "):
            self._banner(text, now)
        elif text.startswith("ALARM:"):
            self._alarm(text)
        elif text == "ok":
            self._ok(now)
        elif text.startswith("error:"):
            self._error(text, now)
        elif self.phase == "settings" and re.match(r"\$\d+=", text):
            self._settings_report.append(text)
        elif text.startswith("[VER:"):
            self.controller_info = text[1:-1].split(":", 2)[-1] if text.count(":") >= 2 else ""

    def tick(self, now):
        if self.outcome is not None:
            return
        if self.phase in ("stream", "finish", "stopping") and now - self._last_poll >= self.poll_interval:
            self._last_poll = now
            self._poll()
        if self.phase == "probe" and now > self._deadline:
            self._soft_reset(now)         # no status: the board may still be booting
        elif self.phase in ("banner", "identify", "settings", "ready", "stopping", "resetting") \
                and now > self._deadline:
            self._timeout()
        elif self.phase in ("stream", "finish") and now - self._last_heard > self.silence_timeout:
            self._finish("fault", "the controller has been silent for %.1f s (link lost or controller "
                         "hung) after step %d" % (self.silence_timeout, self.last_step))

    def pause(self):
        if self.phase in ("stream", "finish") and not self.user_paused:
            self.user_paused = True
            self._write(HOLD)

    def resume(self, now):
        if self.user_paused:
            self.user_paused = False
            self._write(CYCLE_START)

    def operator_done(self, now):
        if self.needs_operator:
            self.needs_operator = ""
            self._released = True         # status reports already on their way still say Hold
            self._last_heard = now        # the wait was the operator's, not a silent controller
            self._write(CYCLE_START)

    def abort(self, now):
        if self.outcome is not None:
            return
        if self.phase in ("stream", "finish"):
            self._stop(now, "aborted", "aborted by the user after step %d" % self.last_step)
        elif self.phase not in ("stopping", "resetting"):
            self._finish("refused", "aborted by the user before the job started")

    def link_lost(self, reason):
        status = "refused" if self.phase in ("probe", "banner", "identify", "settings", "ready") else "fault"
        self._finish(status, "serial link lost (%s) after step %d" % (reason, self.last_step))

    # -- protocol ----------------------------------------------------------------------
    def _phase(self, phase, now, timeout=0.0):
        self.phase, self.state = phase, phase
        self._deadline = now + timeout

    def _soft_reset(self, now):
        self._write(RESET)
        self._phase("banner", now, self.banner_timeout)

    def _status(self, state, now):
        self.state = state
        if self.phase == "probe":
            if state in MOVING or state.split(":")[0] in MOVING:
                self._finish("refused", "the controller reports '%s': it is moving, so it is not reset; "
                             "wait until it is idle" % state)
            else:
                self._soft_reset(now)
        elif self.phase == "ready":
            if state == "Idle":
                self._phase("stream", now)
                self._fill(now)
            elif state == "Alarm":
                self._finish("refused", "the controller is in alarm state (homing required, or a limit "
                             "was hit): home it ($H) or unlock it ($X) and check the machine first")
            else:
                self._finish("refused", "the controller reports '%s' instead of Idle" % state)
        elif self.phase in ("stream", "finish"):
            if state == "Hold:0" and not (self.user_paused or self.needs_operator or self._released):
                # a hold nobody asked for is the program's M0: the operator cuts and reloads
                self.needs_operator = "cut the wire and reload, then continue (after step %d)" % self.last_step
            if self.phase == "finish" and state == "Idle" and self._drained_after_poll is not None \
                    and self._polls_sent > self._drained_after_poll:
                # every line answered, and idle after a poll sent since the last answer: every step
                # is made, synced or not (an Idle read earlier may predate lines still queued)
                self.last_step = max([self.last_step] + [line.step for line in self.lines])
                self._finish("done", "all %d lines acknowledged and the machine is idle; made steps up "
                             "to %d" % (len(self.lines), self.last_step))
            self._report()
        elif self.phase == "stopping" and state in ("Hold:0", "Idle", "Alarm"):
            if state == "Alarm":
                self._finish(*self._stop_outcome)
            else:
                self._write(RESET)
                self._phase("resetting", now, self.banner_timeout)

    def _banner(self, text, now):
        if self.phase in ("probe", "banner"):
            self._write(b"$I\n")
            self._phase("identify", now, self.reply_timeout)
        elif self.phase == "resetting":
            self._finish(*self._stop_outcome)
        elif self.phase in ("stream", "finish", "stopping"):
            self._finish("fault", "the controller reset itself in mid-job ('%s'); its buffers are lost; "
                         "the last step it confirmed is %d" % (text, self.last_step))

    def _ok(self, now):
        if self.phase == "identify":
            if self.build_info and self.controller_info != self.build_info:
                self._finish("refused", "the connected controller identifies as '%s' (Grbl $I build info), "
                             "but the machine profile expects '%s': this is another machine; connect "
                             "the right one, or set its build info with $I=%s"
                             % (self.controller_info, self.build_info, self.build_info))
                return
            self._write(b"$$\n")
            self._phase("settings", now, self.reply_timeout)
        elif self.phase == "settings":
            refusals, self.settings_notes = (self.check_settings("\n".join(self._settings_report))
                                             if self.check_settings else ([], []))
            if refusals:
                self._finish("refused", "the controller's settings do not suit this job: %s; change them "
                             "with $N=value (or the profile)" % "; ".join(refusals))
                return
            self._poll()
            self._phase("ready", now, self.reply_timeout)
        elif self.phase in ("stream", "finish") and self._inflight:
            self._released = False
            index, _ = self._inflight.popleft()
            self._line_done(index, self.lines[index].ack_done)
            if self.phase == "stream":
                self._fill(now)
            elif not self._inflight:
                self._drained_after_poll = self._polls_sent
        elif self.phase == "stopping" and self._inflight:
            # accepted before the hold took effect: it may run, but nothing confirms it did
            index, _ = self._inflight.popleft()
            if self.lines[index].step > self.last_step:
                self._accepted.append(index)

    def _error(self, text, now):
        if self.phase == "identify":
            self._ok(now)    # an old Grbl without $I: nothing to check it against
            return
        if self.phase == "settings":
            self._settings_report = []
            self.settings_notes = ["the controller gave no $$ settings report (%s), so its rates and "
                                   "limits were not checked" % text]
            self._poll()
            self._phase("ready", now, self.reply_timeout)
            return
        if self.phase not in ("stream", "finish") or not self._inflight:
            return
        index, _ = self._inflight.popleft()
        code = int(text.split(":")[1]) if text.split(":")[1].isdigit() else 0
        line = self.lines[index]
        queued = (" (lines queued after it may have run before the feed hold)"
                  if self.character_counting and self._inflight else "")
        self._stop(now, "fault", "the controller rejected line %d '%s' (%s) with %s%s%s"
                   % (index + 1, line.text, "step %d" % line.step if line.step >= 0 else "setup", text,
                      " (%s)" % GRBL_ERRORS[code] if code in GRBL_ERRORS else "", queued))

    def _alarm(self, text):
        code = int(text.split(":")[1]) if text.split(":")[1].isdigit() else 0
        self._finish("fault", "the controller raised %s%s; check the machine, then unlock ($X) or home "
                     "($H); the last step it confirmed is %d"
                     % (text, " (%s)" % GRBL_ALARMS[code] if code in GRBL_ALARMS else "", self.last_step))

    def _unanswered(self):
        return [index for index, _ in self._inflight]

    def _finish(self, status, message, confirmed=True):
        if self.settings_notes and status == "done":     # a fault report keeps to the fault
            message += "; note: " + "; ".join(self.settings_notes)
        super()._finish(status, message, confirmed)

    def _stop(self, now, status, message):
        """Feed hold, then a soft reset once motion has stopped: a known state to resume from."""
        self._stop_outcome = (status, message)
        self._write(HOLD)
        self._phase("stopping", now, self.banner_timeout)

    def _timeout(self):
        what = {"banner": "no Grbl welcome banner within %.1f s after the soft reset: is this a Grbl "
                          "controller, at the right baud rate?" % self.banner_timeout,
                "identify": "no answer to $I within %.1f s" % self.reply_timeout,
                "settings": "no answer to $$ within %.1f s" % self.reply_timeout,
                "ready": "no status report within %.1f s" % self.reply_timeout}
        if self.phase in what:
            self._finish("refused", what[self.phase])
        elif self.phase == "resetting":
            status, message = self._stop_outcome
            self._finish(status, message + " (no banner after the soft reset)")
        else:
            self._finish("fault", "the controller did not stop within %.1f s after a feed hold"
                         % self.banner_timeout)

    def _fill(self, now):
        """Send what the flow control allows.

        Character counting keeps the receive buffer full, but never past a line whose answer
        means "done" (a step's G4 P0, an M0): Grbl parses nothing behind such a line until
        motion stops, so nothing is lost, and a fault leaves at most one step uncertain.
        """
        while self._next < len(self.lines):
            size = len(self.lines[self._next].data)
            if self.character_counting:
                if sum(n for _, n in self._inflight) + size > self.capacity:
                    break
                if self._inflight and self.lines[self._inflight[-1][0]].ack_done:
                    break
            elif self._inflight:
                break
            self._write(self.lines[self._next].data)
            self._inflight.append((self._next, size))
            self._next += 1
        if self._next == len(self.lines) and self.phase == "stream":
            self._phase("finish", now)


class LineStreamer(_Streamer):
    """One line at a time for firmwares without flow control.

    A line with ``ack`` waits for the replies since it was sent (joined by
    newlines, so an acknowledgement can span the lines a firmware prints, such
    as "feeding" then the echoed "60.00") to match it, at most the motion's
    expected ``seconds`` plus ``ack_timeout``; a reply that only confirms
    receipt (``ack_done`` False) is followed by the motion's duration.  A line
    without ``ack`` waits its duration.  Replies matching the line's ``refute``
    mean the firmware took something else than what was sent: a fault, and the
    board is reset (DTR) before it can run it.  ``byte_interval`` spaces every
    byte of the job, across lines too, for firmwares that read byte by byte in
    a slow loop.  A line with no data is an operator action (cut, reload).
    These firmwares have no feed hold: pause stops after the current command.

    Boot: Arduino boards reset when the port opens (DTR) and lose what arrives
    while the bootloader runs.  With ``reset`` the streamer first asks the
    driver to reset the board (``take_actions`` returns "reset"), then waits
    for ``boot_ack`` (a boot message, within ``boot_timeout``) and
    ``boot_seconds`` more (the firmware's own start-up motion), or only
    ``boot_seconds`` when the firmware prints nothing at boot; then it asks for
    the receive buffer to be flushed ("flush") and discards every reply so far,
    so that nothing printed at boot acknowledges a command.
    """

    CONFIRMED_STEPS_ONLY = False  # without replies, a step is made when its time is up

    def __init__(self, lines, total_steps, start_step=0, ack_timeout=2.0, byte_interval=0.0,
                 on_progress=None, reset=False, boot_ack="", boot_seconds=0.0, boot_timeout=5.0):
        super().__init__(lines, total_steps, start_step, on_progress)
        self.ack_timeout, self.byte_interval = ack_timeout, byte_interval
        self.reset, self.boot_ack = reset, boot_ack
        self.boot_seconds, self.boot_timeout = boot_seconds, boot_timeout
        self.paused = False
        self._index = 0
        self._pending = b""        # bytes of the current line not yet written
        self._next_byte = 0.0
        self._last_byte = None     # when the last byte of the job went out
        self._waiting = ""         # "boot", "settle", "ack", "time", "operator" or ""
        self._deadline = 0.0
        self._heard = []           # replies since the current line (or the boot) began
        self._actions = []
        self.unconfirmed_lines = 0

    def start(self, now):
        if not (self.reset or self.boot_ack or self.boot_seconds):
            self._begin(now)
            return
        self.state = "booting"
        if self.reset:
            self._actions.append("reset")
        if self.boot_ack:
            self._waiting, self._deadline = "boot", now + self.boot_timeout
        else:
            self._waiting, self._deadline = "settle", now + self.boot_seconds

    def take_actions(self):
        """What the driver must do to the port: "reset" (pulse DTR), "flush" (drop input)."""
        actions, self._actions = self._actions, []
        return actions

    def receive(self, text, now):
        if self.outcome is not None or self._waiting in ("settle", "operator", ""):
            if self._pending:
                self._heard.append(text.strip())
            return
        self._heard.append(text.strip())
        heard = "\n".join(self._heard)
        if self._waiting == "boot":
            if re.search(self.boot_ack, heard, re.M):
                self._waiting, self._deadline = "settle", now + self.boot_seconds
            return
        if self._pending:
            return
        self._check(now)

    def _check(self, now):
        line = self.lines[self._index]
        heard = "\n".join(self._heard)
        if self._waiting != "ack":
            return
        if re.search(line.ack, heard, re.M):
            if line.ack_done:
                self._complete(now, confirmed=True)
            else:
                self._waiting, self._deadline = "time", now + line.seconds
        elif line.refute and re.search(line.refute, heard, re.M):
            self._actions.append("reset")
            self._finish("fault", "the firmware answered line %d '%s' (%s) with %r, not what it should "
                         "print for what was sent (%r): it holds something else (a board that was not "
                         "reset, or bytes lost); the board was reset through DTR before it could run it"
                         % (self._index + 1, line.text, self._where(line), heard[-200:], line.ack))

    @staticmethod
    def _where(line):
        return "step %d" % line.step if line.step >= 0 else "setup"

    def tick(self, now):
        if self.outcome is not None:
            return
        if self._waiting == "boot" and now > self._deadline:
            self._finish("refused", "no boot message from the firmware within %.1f s after the board was "
                         "reset (expected %r): is it the right firmware, at the right baud rate?"
                         % (self.boot_timeout, self.boot_ack))
        elif self._waiting == "settle" and now >= self._deadline:
            self._actions.append("flush")
            self._begin(now)
        elif self._pending and now >= self._next_byte:
            self._send_bytes(now)
        elif self._waiting == "ack" and not self._pending and now > self._deadline:
            line = self.lines[self._index]
            self._finish("fault", "no reply from the firmware to line %d '%s' (%s) within %.1f s "
                         "(expected %r)" % (self._index + 1, line.text, self._where(line),
                                            line.seconds + self.ack_timeout, line.ack))
        elif self._waiting == "time" and now >= self._deadline:
            self.unconfirmed_lines += 1
            self._complete(now, confirmed=False)

    def pause(self):
        self.paused = True

    def resume(self, now):
        if self.paused:
            self.paused = False
            if not self._waiting and not self._pending and self.state != "booting":
                self._advance(now)

    def operator_done(self, now):
        if self._waiting == "operator":
            self.needs_operator = ""
            self._complete(now, confirmed=True)

    def abort(self, now):
        if self.state == "booting":
            self._finish("refused", "aborted by the user before the job started")
            return
        running = " (the command in progress may still be running)" if self._waiting else ""
        self._finish("aborted", "aborted by the user after step %d%s" % (self.last_step, running))

    def link_lost(self, reason):
        status = "refused" if self.state == "booting" else "fault"
        self._finish(status, "serial link lost (%s) after step %d" % (reason, self.last_step))

    def _begin(self, now):
        self.state = "sending"
        self._waiting, self._heard = "", []
        if not self.paused:
            self._advance(now)

    def _unanswered(self):
        """The current line, once any of its bytes went out, until its reply or its time is up."""
        current = self.lines[self._index] if self._index < len(self.lines) else None
        started = current is not None and current.data and (self._waiting in ("ack", "time")
                                                             or self._pending != current.data)
        return [self._index] if started else []

    def _complete(self, now, confirmed):
        self._waiting = ""
        self._line_done(self._index, confirmed)
        self._index += 1
        if not self.paused:
            self._advance(now)

    def _advance(self, now):
        self._heard = []
        if self._index == len(self.lines):
            note = ("" if not self.unconfirmed_lines else
                    "; %d line(s) have no completion acknowledgement from this firmware, so their "
                    "completion is timed, not confirmed" % self.unconfirmed_lines)
            self._finish("done", "sent all %d lines; made steps up to %d%s"
                         % (len(self.lines), self.last_step, note), confirmed=not self.unconfirmed_lines)
            return
        line = self.lines[self._index]
        if not line.data:
            self._waiting = "operator"
            self.needs_operator = "cut the wire and reload, then continue (step %d)" % line.step
            self._report()
            return
        self._pending = line.data
        gap = self.byte_interval if self._last_byte is not None else 0.0
        self._next_byte = max(now, (self._last_byte or now) + gap)
        if now >= self._next_byte:
            self._send_bytes(now)

    def _send_bytes(self, now):
        line = self.lines[self._index]
        if self.byte_interval > 0:
            self._write(self._pending[:1])
            self._pending = self._pending[1:]
            self._next_byte = now + self.byte_interval
        else:
            self._write(self._pending)
            self._pending = b""
        self._last_byte = now
        if not self._pending:
            self._waiting = "ack" if line.ack else "time"
            self._deadline = now + (line.seconds + self.ack_timeout if line.ack else line.seconds)
            if line.ack:
                self._check(now)       # replies to its first bytes may already be in
