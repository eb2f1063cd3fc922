"""The sender over real pseudo-terminals: a Grbl emulator, bad ports (DIY firmwares: test_wirewb_firmware_replay).

Every test is bounded: short timeouts, small programs, emulators closed in finally.
"""
import dataclasses
import os
import re
import select
import threading
import time

import pytest
import serial

from grbl_emulator import GrblEmulator
from WireWorkbench.errors import WireWBError
from WireWorkbench.fabrication import bend_program, exporters, serial_link
from WireWorkbench.fabrication.bend_program import BendProgram

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HOOK = bend_program.load(os.path.join(ROOT, "examples", "programs", "hook.json"))
BRACKET = bend_program.load(os.path.join(ROOT, "examples", "programs", "bracket.json"))
FAST = {"probe_timeout": 0.3, "banner_timeout": 1.0, "reply_timeout": 1.0, "silence_timeout": 0.6}
MOTION = re.compile(r"^G[01] [XYZ]")


def motion(texts):
    return [text for text in texts if MOTION.match(text)]


def send(program, emulator, **options):
    options.setdefault("timeouts", FAST)
    options.setdefault("operator", lambda message: True)
    return serial_link.send(program, "grbl-bender", emulator.port, **options)


@pytest.mark.parametrize("character_counting", [False, True])
def test_whole_job_every_line_received_once_in_order(character_counting):
    lines = exporters.job_lines(HOOK, "grbl", "grbl-bender")
    progress, asked = [], []
    with GrblEmulator() as emulator:
        start = time.monotonic()
        outcome = send(HOOK, emulator, character_counting=character_counting, on_progress=progress.append,
                       operator=lambda message: asked.append(message) or True)
        elapsed = time.monotonic() - start
        assert outcome.status == "done" and outcome.confirmed and outcome.last_step == len(HOOK.steps) - 1
        assert emulator.received == ["$I"] + [line.text for line in lines]
        assert emulator.executed == motion(line.text for line in lines)
        assert emulator.overflowed == 0 and emulator.resets_while_moving == 0
        assert len(emulator.status_polls) <= 5 * elapsed + 3
    assert asked == ["cut the wire and reload, then continue (after step 4)"]
    assert [p.last_step for p in progress] == sorted(p.last_step for p in progress)
    assert progress[-1].last_step == len(HOOK.steps) - 1


FAULTS = {   # emulator options for a fault on line n, and what the report must say
    "error": (lambda n: {"error_at": {n: 20}}, "rejected line 12 'G1 X-50.100 F3000' (step 4) with error:20"),
    "alarm": (lambda n: {"alarm_at": {n: 1}}, "raised ALARM:1 (Hard limit triggered"),
    "reset": (lambda n: {"reset_after": n}, "reset itself in mid-job"),
    "silent": (lambda n: {"silent_after": n - 1}, "silent for 0.6 s"),
    "drop": (lambda n: {"drop_after": n}, "serial link lost ("),
}


@pytest.mark.parametrize("fault", sorted(FAULTS))
def test_fault_then_resume_makes_every_bend_once(fault):
    """A fault on the first line of step 4; the resumed job starts at step 4 and nothing repeats."""
    lines = exporters.job_lines(BRACKET, "grbl", "grbl-bender")
    first_of_step_4 = next(i for i, line in enumerate(lines) if line.step == 4)
    options, report = FAULTS[fault]
    with GrblEmulator(**options(first_of_step_4 + 2)) as emulator:   # +1 for $I, 1-based
        outcome = send(BRACKET, emulator)
        first_run = list(emulator.executed)
    assert outcome.status == "fault" and outcome.last_step == 3 and outcome.resume_from == 4
    assert report in outcome.message
    assert "--resume-from 4" in outcome.message and "partly made" not in outcome.message
    with GrblEmulator() as emulator:
        resumed = send(BRACKET, emulator, start_step=outcome.resume_from)
        second_run = list(emulator.executed)
    assert resumed.status == "done"
    assert first_run + second_run == motion(line.text for line in lines)


def test_resume_skips_what_was_made_and_repeats_the_preamble_only():
    resumed = exporters.job_lines(BRACKET, "grbl", "grbl-bender", start_step=4)
    with GrblEmulator() as emulator:
        send(BRACKET, emulator, start_step=4)
        assert emulator.received == ["$I"] + [line.text for line in resumed]
    assert [line.text for line in resumed[:2]] == ["G21", "G91"] and resumed[2].step == 4


def test_fault_in_mid_step_is_reported_as_partly_made():
    lines = exporters.job_lines(BRACKET, "grbl", "grbl-bender")
    return_move = next(i for i, line in enumerate(lines) if line.step == 4) + 1
    with GrblEmulator(error_at={return_move + 2: 33}) as emulator:
        outcome = send(BRACKET, emulator)
    assert outcome.resume_from == 4
    assert "step 4 may be partly made (1 of its lines were carried out or accepted)" in outcome.message


def test_long_line_is_refused_like_grbl_does():
    with GrblEmulator() as emulator:
        fd = os.open(emulator.port, os.O_RDWR | os.O_NOCTTY)
        try:
            os.write(fd, b"G1 X" + b"1" * 80 + b"\n")
            reply, deadline = b"", time.monotonic() + 1.0
            while b"error:11" not in reply and time.monotonic() < deadline:
                if select.select([fd], [], [], 0.05)[0]:
                    reply += os.read(fd, 256)
        finally:
            os.close(fd)
    assert b"error:11" in reply


def test_controller_that_never_sends_its_banner():
    master, slave = os.openpty()                  # a live port with nothing that answers
    try:
        with pytest.raises(WireWBError, match="no Grbl welcome banner within 1.0 s"):
            serial_link.send(BRACKET, "grbl-bender", os.ttyname(slave), timeouts=FAST)
    finally:
        os.close(master)
        os.close(slave)


def test_port_that_does_not_exist():
    with pytest.raises(WireWBError, match="serial port /dev/wirewb-nowhere does not exist; ports found"):
        serial_link.send(BRACKET, "grbl-bender", "/dev/wirewb-nowhere", timeouts=FAST)


def test_port_that_is_busy():
    with GrblEmulator() as emulator:
        holder = serial.Serial(emulator.port, exclusive=True)
        try:
            with pytest.raises(WireWBError, match="is busy: another program"):
                send(BRACKET, emulator)
        finally:
            holder.close()


def test_connected_controller_is_another_machine():
    with GrblEmulator(build_info="laser-cutter") as emulator:
        with pytest.raises(WireWBError, match="identifies as 'laser-cutter'.*expects 'wirewb-grbl-bender'"):
            send(BRACKET, emulator)
        assert emulator.received == ["$I"]        # not one line of the job went out


def test_program_for_another_machine_and_wrong_protocol():
    other = dataclasses.replace(BRACKET, machine="tuneit-desktop")
    with pytest.raises(WireWBError, match="made for machine 'tuneit-desktop', but the machine chosen is 'grbl-bender'"):
        serial_link.send(other, "grbl-bender", "/dev/null")
    with pytest.raises(WireWBError, match="machine 'grbl-bender' speaks grbl, not htm"):
        serial_link.send(BRACKET, "grbl-bender", "/dev/null", protocol_name="htm")
    hook2d = dataclasses.replace(HOOK, machine="fabmo-diwire")
    with pytest.raises(WireWBError, match="FabMo takes jobs through its dashboard"):
        serial_link.send(hook2d, "fabmo-diwire", "/dev/null")
    with pytest.raises(WireWBError, match="cannot start at step 9: the program has steps 0 to 8"):
        serial_link.send(BRACKET, "grbl-bender", "/dev/null", start_step=9)


def test_abort_from_another_thread_holds_then_resets():
    control = serial_link.Control()
    with GrblEmulator(move_seconds=0.05) as emulator:
        threading.Timer(0.4, control.request, ("abort",)).start()
        outcome = send(HOOK, emulator, control=control)
        assert emulator.resets_while_moving == 0
    assert outcome.status == "aborted" and outcome.resume_from is not None


def test_pause_and_resume_from_another_thread():
    control = serial_link.Control()
    lines = exporters.job_lines(HOOK, "grbl", "grbl-bender")
    with GrblEmulator(move_seconds=0.01) as emulator:
        threading.Timer(0.3, control.request, ("pause",)).start()
        threading.Timer(0.8, control.request, ("resume",)).start()
        start = time.monotonic()
        outcome = send(HOOK, emulator, control=control)
        assert outcome.status == "done" and time.monotonic() - start > 0.8
        assert emulator.received == ["$I"] + [line.text for line in lines]
        assert emulator.executed == motion(line.text for line in lines)


def test_pygrbl_streamer_an_independent_host_drives_the_emulator():
    """The emulator checked against pygrbl-streamer, a Grbl host from PyPI (character counting)."""
    grbl_host = pytest.importorskip("pygrbl_streamer", reason="pygrbl-streamer (requirements-pypi.txt) missing")
    program = BendProgram(steps=BRACKET.steps[:-1], machine="grbl-bender")   # no M0: it cannot pause
    commands = [line.text for line in exporters.job_lines(program, "grbl", "grbl-bender")]
    with GrblEmulator() as emulator:
        host = grbl_host.GrblStreamer(emulator.port)
        try:
            host.connect()
            assert host.stream(commands, total=len(commands), ack_timeout=5, completion_timeout=10)
        finally:
            host.disconnect()
        assert emulator.received == ["$X"] + commands      # it unlocks after connecting
        assert emulator.overflowed == 0
        assert emulator.executed == motion(commands)


# The DIY firmwares' senders: tests/test_wirewb_firmware_replay.py, against models of their sources.
