"""Send a bend program to a machine, or replay it in the simulator instead (dry run).

``send`` checks that the machine profile speaks the protocol and (through the
exporter) that the program keeps the machine's limits; a program made for another
machine is fine, its angles being the wire's geometry with the chosen machine's
springback applied (exporters.machine_choice, the rule of export as well).  It exports the job lines of the machine's format (from ``start_step`` to resume
after a fault), opens the port and runs the protocol's state machine until it
reports an Outcome.  Everything the controller says goes to ``log``; progress
to ``on_progress``; an operator action (cut, reload) to ``operator``, which
returns True to go on or False to abort.  ``control`` (a Control) lets another
thread (a GUI button, a signal handler) pause, resume or abort.  A send that does
not complete is kept in the journal; the next ``start_step`` must then neither
repeat nor skip a step unless ``checked`` (the operator looked at the wire).
"""
import re
import threading
import time

from ...errors import WireWBError
from .. import exporters
from ..exporters import grbl
from ..bend_program import BendProgram, end_gap, replay
from . import journal, protocol
from .transport import LinkLost, SerialTransport

STREAMED = {name: module.PROTOCOL for name, module in exporters.MODULES.items() if module.PROTOCOL}


class Control:
    """Thread-safe requests to a running send."""

    def __init__(self):
        self._lock = threading.Lock()
        self._requests = []

    def request(self, what):
        assert what in ("pause", "resume", "abort")
        with self._lock:
            self._requests.append(what)

    def take(self):
        with self._lock:
            requests, self._requests = self._requests, []
        return requests


def serial_settings(machine):
    """The profile's ``serial`` block: baudrate and (Grbl) build_info, validated."""
    block = machine.extra.get("serial", {})
    if not isinstance(block, dict) or set(block) - {"baudrate", "build_info"}:
        raise WireWBError("machine profile '%s': 'serial' must be an object with baudrate and "
                          "optionally build_info" % machine.name)
    baudrate = block.get("baudrate", 115200)
    if isinstance(baudrate, bool) or not isinstance(baudrate, int) or baudrate <= 0:
        raise WireWBError("machine profile '%s': serial.baudrate must be a positive whole number"
                          % machine.name)
    build_info = block.get("build_info", "")
    if not isinstance(build_info, str):
        raise WireWBError("machine profile '%s': serial.build_info must be text" % machine.name)
    return {"baudrate": baudrate, "build_info": build_info}


def machine_format(machine, protocol_name=None):
    """The format to stream to this machine: the profile's "format", or the one asked for."""
    own = machine.extra.get("format")
    if own is not None and own not in exporters.FORMATS:
        raise WireWBError("machine profile '%s': format '%s' is not one of %s"
                          % (machine.name, own, ", ".join(exporters.FORMATS)))
    chosen = protocol_name or own
    if chosen is None:
        raise WireWBError("machine profile '%s' names no format; pass --protocol (one of %s)"
                          % (machine.name, ", ".join(STREAMED)))
    if own is not None and protocol_name and protocol_name != own:
        raise WireWBError("machine '%s' speaks %s, not %s; pick the machine that is connected "
                          "(--machine) or its protocol" % (machine.name, own, protocol_name))
    if chosen not in STREAMED:
        raise WireWBError("format '%s' is not streamed over a serial port (%s); export it with "
                          "'wirewb export' and load the file on the machine"
                          % (chosen, "FabMo takes jobs through its dashboard" if chosen == "fabmo"
                             else "it is a file for another CAM"))
    return chosen


DEFAULT_PROTOCOL = "grbl"   # the most common bender controller, when neither program nor user names one


def send_machine(program, protocol_name=None, machine_name=None):
    """(machine, why) to stream ``program`` to: exporters.machine_choice for the protocol asked
    for, else for the format of --machine or of the program's machine if it is streamed, else
    for DEFAULT_PROTOCOL."""
    format_name = protocol_name
    if not format_name and not machine_name:
        own = exporters.machine_profile(program.machine).extra.get("format") if program.machine else None
        format_name = own if own in STREAMED else DEFAULT_PROTOCOL
    return exporters.machine_choice(format_name, program, machine_name)


def send(program, machine, port, protocol_name=None, start_step=0, character_counting=False,
         on_progress=None, operator=None, log=None, control=None, timeouts=None, checked=False):
    """Stream the program to the controller on ``port``; returns a protocol.Outcome.

    Raises WireWBError when nothing could be sent (bad port, no banner, wrong
    machine); a fault in mid-job comes back as an Outcome with resume_from.
    """
    machine = exporters.machine_profile(machine)
    format_name = machine_format(machine, protocol_name)
    link_settings = serial_settings(machine)
    lines = exporters.job_lines(program, format_name, machine, start_step)
    journal.check_resume(program, machine.name, start_step, checked)
    streamer = _streamer(format_name, machine, lines, len(program.steps), start_step,
                         character_counting, link_settings, on_progress, timeouts or {})
    transport = SerialTransport(port, link_settings["baudrate"])
    try:
        outcome = _run(streamer, transport, operator, log or (lambda direction, text: None),
                       control or Control())
    finally:
        transport.close()
    if outcome.status == "refused":
        raise WireWBError("%s: %s" % (port, outcome.message))
    journal.record(program, machine.name, outcome)
    return outcome


def _streamer(format_name, machine, lines, total_steps, start_step, character_counting,
              link_settings, on_progress, timeouts):
    if STREAMED[format_name] == "grbl":
        return protocol.GrblStreamer(lines, total_steps, start_step, character_counting,
                                     build_info=link_settings["build_info"], on_progress=on_progress,
                                     check_settings=lambda report: grbl.settings_verdict(report, machine),
                                     **timeouts)
    module = exporters.module_for(format_name)
    byte_interval = module.settings(machine).get("byte_interval_s", 0.0)
    return protocol.LineStreamer(lines, total_steps, start_step, byte_interval=byte_interval,
                                 on_progress=on_progress, **{**module.boot(machine), **timeouts})


def _run(streamer, transport, operator, log, control):
    clock = time.monotonic
    streamer.start(clock())
    while streamer.outcome is None:
        try:
            _flush(streamer, transport, log)
            for text in transport.read_lines():
                log("<", text)
                streamer.receive(text, clock())
            streamer.tick(clock())
        except LinkLost as exc:
            streamer.link_lost(str(exc))
            break
        for request in control.take():
            if request == "abort":
                streamer.abort(clock())
            elif request == "pause":
                streamer.pause()
            else:
                streamer.resume(clock())
        if streamer.needs_operator and streamer.outcome is None:
            go_on = operator(streamer.needs_operator) if operator else False
            if go_on:
                streamer.operator_done(clock())
            else:
                streamer.abort(clock())
    try:
        _flush(streamer, transport, log)
    except LinkLost:
        pass
    return streamer.outcome


REALTIME_NAMES = {b"?": "?", b"!": "! (feed hold)", b"~": "~ (cycle start)", b"\x18": "Ctrl-X (soft reset)"}


def _flush(streamer, transport, log):
    for action in getattr(streamer, "take_actions", list)():   # board resets and input flushes
        if action == "reset":
            log("-", "board reset through DTR" if transport.reset_board()
                else "the port has no DTR line: the board resets only when the port opens")
        else:
            transport.flush_input()
    data = streamer.take_output()
    if not data:
        return
    if isinstance(streamer, protocol.GrblStreamer):
        # Grbl's real-time bytes never occur inside a G-code line, so they can be told apart
        for token in re.findall(rb"[?!~\x18]|[^?!~\x18\n]*\n", data):
            log(">", REALTIME_NAMES.get(token) or token.decode("ascii", errors="replace").rstrip("\n"))
    elif data.rstrip(b"\n").isascii() and data.rstrip(b"\n").decode("ascii").isprintable():
        log(">", data.decode("ascii").rstrip("\n"))
    else:
        log(">", data.hex(" "))
    transport.write(data)


def dry_run(program, machine, protocol_name=None, start_step=0, on_progress=None):
    """Replay, in the simulator, exactly the lines ``send`` would stream.

    The lines are parsed back by the format's own reader into a bend program
    and replayed (bend_program.replay); the result is compared with the
    replay of the program itself.  Returns (Outcome, report dict).
    """
    machine = exporters.machine_profile(machine)
    format_name = machine_format(machine, protocol_name)
    lines = exporters.job_lines(program, format_name, machine, start_step)
    sent = [line for line in lines if line.data]
    data = b"".join(line.data for line in sent)
    parsed = exporters.program_from_lines(sent, format_name, machine)
    made = replay(parsed)
    last_step = -1
    for index, line in enumerate(lines):
        if line.step >= 0:
            last_step = line.step
        if on_progress:
            on_progress(protocol.Progress(last_step, len(program.steps), index + 1, len(lines), "dry run"))
    end_error, heading_error = end_gap(parsed, program.steps[start_step:])
    report = {"format": format_name, "machine": machine.name, "lines": len(sent),
              "bytes": len(data), "operator_pauses": sum(1 for line in lines if line.pause),
              "wire_length_mm": round(parsed.total_length(), 3),
              "designed_length_mm": round(BendProgram(program.steps[start_step:]).total_length(), 3),
              "end_point_mm": [round(float(v), 3) for v in made.points[-1]],
              "end_point_error_mm": round(end_error, 4), "end_heading_error_deg": round(heading_error, 4)}
    paced = sum(line.seconds for line in lines)
    if paced:   # firmwares without completion replies: how long the sender will wait in all
        report["paced_seconds"] = round(paced, 2)
    outcome = protocol.Outcome("done", "dry run: %d lines would be sent; the replayed wire ends %.3f mm "
                               "from the designed end" % (len(sent), end_error), last_step, None, False)
    return outcome, report
