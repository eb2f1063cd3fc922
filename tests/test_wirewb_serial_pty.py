"""The sender over real pseudo-terminals: a Grbl emulator, bad ports (DIY firmwares: test_wirewb_firmware_replay).

Every test is bounded: short timeouts, small programs, emulators closed in finally.
"""
import dataclasses
import os
import re
import select
import signal
import subprocess
import sys
import threading
import time

import pytest
import serial

from grbl_emulator import GrblEmulator
from WireWorkbench.errors import WireWBError
from WireWorkbench.fabrication import bend_program, exporters, serial_link
from WireWorkbench.fabrication.bend_program import BendProgram
from WireWorkbench.profiles import load_machine

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HOOK = bend_program.load(os.path.join(ROOT, "examples", "programs", "hook.json"))
BRACKET = bend_program.load(os.path.join(ROOT, "examples", "programs", "bracket.json"))
FAST = {"probe_timeout": 0.3, "banner_timeout": 1.0, "reply_timeout": 1.0, "silence_timeout": 0.6}
MOTION = re.compile(r"^G[01] [XYZ]")
HANDSHAKE = ["$I", "$$"]               # identity and settings, before the job
JOB_OFFSET = len(HANDSHAKE) + 1        # emulator fault numbers count from 1, handshake included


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
        assert emulator.received == HANDSHAKE + [line.text for line in lines]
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
    "mute": (lambda n: {"mute_at": n}, "silent for 0.6 s"),
    "drop": (lambda n: {"drop_after": n}, "serial link lost ("),
}


def steps_made(executed, lines):
    """What the operator sees on the wire: the steps whose every motion ran, and a step half made."""
    ran = list(executed)
    made = -1
    for step in sorted({line.step for line in lines if line.step >= 0}):
        wanted = motion(line.text for line in lines if line.step == step)
        if ran[:len(wanted)] != wanted:
            assert not ran or not wanted or ran[0] != wanted[0], "step %d half made" % step
            break
        ran, made = ran[len(wanted):], step
    return made


def operator_resumes(program, outcome, executed, lines, **options):
    """Resume as the operator would: after looking at the wire whenever the report says to."""
    made = steps_made(executed, lines)
    if outcome.uncertain_steps:
        assert "--checked" in outcome.message
        with GrblEmulator() as emulator, pytest.raises(WireWBError, match="uncertain.*look at the wire"):
            send(program, emulator, start_step=outcome.resume_from, **options)
        assert outcome.uncertain_steps[0] <= made + 1 <= outcome.uncertain_steps[-1] + 1
    else:
        assert made == outcome.last_step
    if made + 1 == len(program.steps):
        return []                                  # the wire is finished
    with GrblEmulator() as emulator:
        resumed = send(program, emulator, start_step=made + 1, checked=bool(outcome.uncertain_steps),
                       **options)
        assert resumed.status == "done"
        return list(emulator.executed)


@pytest.mark.parametrize("character_counting", [False, True])
@pytest.mark.parametrize("fault", sorted(FAULTS))
def test_fault_then_resume_makes_every_motion_once(fault, character_counting):
    """A fault on the first line of step 4 (step 5, a single feed, for the mute): the faulted run
    and the resume together carry out every motion of the program once, in order."""
    lines = exporters.job_lines(BRACKET, "grbl", "grbl-bender")
    faulted_step = 5 if fault == "mute" else 4
    first_line = next(i for i, line in enumerate(lines) if line.step == faulted_step)
    options, report = FAULTS[fault]
    with GrblEmulator(**options(first_line + JOB_OFFSET)) as emulator:
        outcome = send(BRACKET, emulator, character_counting=character_counting)
        first_run = list(emulator.executed)
    assert outcome.status == "fault" and outcome.last_step == faulted_step - 1
    assert outcome.resume_from == faulted_step and report in outcome.message
    in_flight = fault in ("alarm", "reset", "silent", "mute", "drop")
    if fault == "error" and character_counting:
        # Grbl goes on with the lines behind a rejected one: the rest of step 4 may have run
        assert outcome.uncertain_steps == (4,) and "lines queued after it may have run" in outcome.message
        assert "step 4 may be partly made" in outcome.message
        return
    assert outcome.uncertain_steps == ((faulted_step,) if in_flight else ())
    if in_flight:
        assert "line %d '%s' (step %d)" % (first_line + 1, lines[first_line].text, faulted_step) in outcome.message
        assert "sent but never answered: the machine may have carried" in outcome.message
    second_run = operator_resumes(BRACKET, outcome, first_run, lines, character_counting=character_counting)
    assert first_run + second_run == motion(line.text for line in lines)


@pytest.mark.parametrize("character_counting", [False, True])
@pytest.mark.parametrize("from_end", [1, 2, 3])
def test_error_on_the_last_lines_of_a_slow_controller_is_never_done(from_end, character_counting):
    """A controller that takes 50 ms a line, rejecting one of the last lines (the last feed, its
    G4 P0, the M2): status reports say Idle while lines still wait in its buffer, and the
    sender must not take that for the end of the job."""
    program = BendProgram(steps=BRACKET.steps[:-1], machine="grbl-bender")      # ends with a feed
    lines = exporters.job_lines(program, "grbl", "grbl-bender")
    rejected = len(lines) - from_end
    with GrblEmulator(line_seconds=0.05, error_at={rejected + JOB_OFFSET: 20}) as emulator:
        outcome = send(program, emulator, character_counting=character_counting)
        first_run = list(emulator.executed)
    assert outcome.status == "fault"
    assert "rejected line %d '%s'" % (rejected + 1, lines[rejected].text) in outcome.message
    if lines[rejected].step < 0:       # the M2: every step was made and confirmed
        assert outcome.resume_from is None and outcome.last_step == len(program.steps) - 1
        assert first_run == motion(line.text for line in lines)
        return
    second_run = operator_resumes(program, outcome, first_run, lines, character_counting=character_counting)
    assert first_run + second_run == motion(line.text for line in lines)


@pytest.mark.parametrize("character_counting", [False, True])
def test_slow_controller_streams_the_whole_job(character_counting):
    program = BendProgram(steps=BRACKET.steps[:-1], machine="grbl-bender")
    lines = exporters.job_lines(program, "grbl", "grbl-bender")
    with GrblEmulator(line_seconds=0.05) as emulator:
        outcome = send(program, emulator, character_counting=character_counting)
        assert outcome.status == "done" and emulator.received == HANDSHAKE + [line.text for line in lines]
        assert emulator.executed == motion(line.text for line in lines)


def test_resume_after_a_fault_neither_repeats_nor_skips_without_the_operator():
    lines = exporters.job_lines(BRACKET, "grbl", "grbl-bender")
    first_of_step_4 = next(i for i, line in enumerate(lines) if line.step == 4)
    with GrblEmulator(error_at={first_of_step_4 + JOB_OFFSET: 20}) as emulator:
        outcome = send(BRACKET, emulator)
    assert outcome.resume_from == 4 and not outcome.uncertain_steps
    for start, refusal in ((2, "confirmed steps up to 3 as made: starting at step 2 would make steps 2 to 3 twice"),
                           (6, "would skip steps 4 to 5")):
        with GrblEmulator() as emulator:
            with pytest.raises(WireWBError, match=refusal):
                send(BRACKET, emulator, start_step=start)
            assert emulator.received == []          # refused before the port was opened
    with GrblEmulator() as emulator:                  # on purpose, the operator says so
        assert send(BRACKET, emulator, start_step=6, checked=True).status == "done"
    with GrblEmulator() as emulator:                  # the record is gone once a send completes
        assert send(BRACKET, emulator, start_step=2).status == "done"


def test_cli_after_a_line_in_flight_resumes_only_once_the_operator_checked():
    """The feed of step 5 runs but its ok never comes: `wirewb send` says so, refuses a bare
    --resume-from, and takes the operator's --checked (the feed was made: resume at 6)."""
    lines = exporters.job_lines(BRACKET, "grbl", "grbl-bender")
    feed = next(i for i, line in enumerate(lines) if line.step == 5)
    program = os.path.join(ROOT, "examples", "programs", "bracket.json")

    def wirewb_send(port, *options):
        return subprocess.run([os.path.join(ROOT, "wirewb"), "send", program, "--port", port,
                               "--continue-at-cuts"] + list(options), capture_output=True, text=True, timeout=60)

    with GrblEmulator(mute_at=feed + JOB_OFFSET) as emulator:
        faulted = wirewb_send(emulator.port)
        first_run = list(emulator.executed)
    report = faulted.stderr.splitlines()[-1]            # after the progress lines
    assert faulted.returncode == 2 and "Traceback" not in faulted.stderr
    assert "line %d 'G1 Y25.000 F600' (step 5) was sent but never answered" % (feed + 1) in report
    assert "if step 5 was not made, resume with --resume-from 5 --checked; if it was, with --resume-from 6" \
        in report
    assert first_run[-1] == "G1 Y25.000 F600"                      # it was made
    with GrblEmulator() as emulator:
        refused = wirewb_send(emulator.port, "--resume-from", "5")
        assert refused.returncode == 2 and "left step 5 uncertain" in refused.stderr
        assert emulator.received == []
    with GrblEmulator() as emulator:
        resumed = wirewb_send(emulator.port, "--resume-from", "6", "--checked")
        second_run = list(emulator.executed)
    assert resumed.returncode == 0, resumed.stderr
    assert first_run + second_run == motion(line.text for line in lines)


def test_stock_grbl_board_streams_with_the_built_in_profile():
    """A stock Grbl 1.1h answers $I with an empty build info: the built-in profile accepts it."""
    lines = exporters.job_lines(HOOK, "grbl", "grbl-bender")
    with GrblEmulator(build_info="") as emulator:
        outcome = send(HOOK, emulator)
        assert outcome.status == "done" and emulator.received == HANDSHAKE + [line.text for line in lines]


def test_emulator_command_line_prints_its_port_and_streams(tmp_path):
    """The emulator's command line, as the README shows it, driven by `wirewb send`."""
    emulator = subprocess.Popen([sys.executable, os.path.join(ROOT, "tests", "grbl_emulator.py"),
                                 "--move-seconds", "0.002"], stdout=subprocess.PIPE, text=True)
    try:
        port = re.match(r"Grbl emulator on (\S+)", emulator.stdout.readline()).group(1)
        sent = subprocess.run([os.path.join(ROOT, "wirewb"), "send", os.path.join(ROOT, "examples", "programs",
                               "bracket.json"), "--port", port, "--continue-at-cuts"],
                              capture_output=True, text=True, timeout=60)
        assert sent.returncode == 0, sent.stderr
        assert "all 40 lines acknowledged" in sent.stdout
    finally:
        emulator.send_signal(signal.SIGINT)
        summary = emulator.communicate(timeout=10)[0]
    assert "received 42 lines" in summary


def test_resume_skips_what_was_made_and_repeats_the_preamble_only():
    resumed = exporters.job_lines(BRACKET, "grbl", "grbl-bender", start_step=4)
    with GrblEmulator() as emulator:
        send(BRACKET, emulator, start_step=4)
        assert emulator.received == HANDSHAKE + [line.text for line in resumed]
    assert [line.text for line in resumed[:2]] == ["G21", "G91"] and resumed[2].step == 4


def test_fault_in_mid_step_is_reported_as_partly_made():
    lines = exporters.job_lines(BRACKET, "grbl", "grbl-bender")
    return_move = next(i for i, line in enumerate(lines) if line.step == 4) + 1
    with GrblEmulator(error_at={return_move + JOB_OFFSET: 33}) as emulator:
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
    """An identity check is the user's choice: a profile of their own with serial.build_info."""
    machine = load_machine("grbl-bender")
    own = dataclasses.replace(machine, extra=dict(machine.extra, serial={"baudrate": 115200,
                                                                         "build_info": "my-bender"}))
    with GrblEmulator(build_info="laser-cutter") as emulator:
        with pytest.raises(WireWBError, match="identifies as 'laser-cutter'.*expects 'my-bender'"):
            serial_link.send(BRACKET, own, emulator.port, timeouts=FAST)
        assert emulator.received == ["$I"]        # not one line of the job went out


def test_program_for_another_machine_and_wrong_protocol():
    other = dataclasses.replace(BRACKET, machine="tuneit-desktop")   # geometry: any machine whose limits it keeps
    outcome, report = serial_link.dry_run(other, "grbl-bender")
    assert report["machine"] == "grbl-bender" and report["end_point_error_mm"] < 1e-3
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
    with GrblEmulator(move_seconds=0.05) as emulator:   # the hook's arc is one held move: slow moves
        threading.Timer(0.3, control.request, ("pause",)).start()
        threading.Timer(0.8, control.request, ("resume",)).start()
        start = time.monotonic()
        outcome = send(HOOK, emulator, control=control)
        assert outcome.status == "done" and time.monotonic() - start > 0.8
        assert emulator.received == HANDSHAKE + [line.text for line in lines]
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


def test_settings_that_stop_the_job_are_refused_and_slow_rates_are_said():
    """$$ before the first line: soft limits on would stop the job part way (refused); rates below
    the profile's only slow it, as Grbl caps them (said in the outcome)."""
    with GrblEmulator(settings={20: 1}) as emulator:
        with pytest.raises(WireWBError, match=r"settings do not suit this job: \$20=1, but machine 'grbl-bender' "
                                              r"needs \$20=0: soft limits off"):
            send(BRACKET, emulator)
        assert emulator.received == HANDSHAKE
    with GrblEmulator() as emulator:                       # stock rates: 500 units/min on every axis
        outcome = send(BRACKET, emulator)
    assert outcome.status == "done"
    assert "note: $110=500, but machine 'grbl-bender' needs $110>=3000" in outcome.message
    with GrblEmulator(settings={110: 3000, 111: 600, 112: 1800}) as emulator:
        assert "note" not in send(BRACKET, emulator).message
