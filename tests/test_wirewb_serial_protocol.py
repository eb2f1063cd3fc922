"""The sending state machines on scripted controller replies (no port, no clock)."""
import os

import pytest
from hypothesis import given, settings, strategies as st

from WireWorkbench.fabrication import bend_program, exporters
from WireWorkbench.fabrication.exporters.common import Line
from WireWorkbench.fabrication.serial_link.protocol import GrblStreamer, LineStreamer

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BRACKET = bend_program.load(os.path.join(ROOT, "examples", "programs", "bracket.json"))
LINES = exporters.job_lines(BRACKET, "grbl", "grbl-bender")
BANNER = "Grbl 1.1h ['$' for help]"


def connected(character_counting=False, **options):
    """A GrblStreamer taken through reset, banner, $I, $$ and the Idle check."""
    streamer = GrblStreamer(LINES, len(BRACKET.steps), character_counting=character_counting,
                            build_info="wirewb-grbl-bender", **options)
    streamer.start(0.0)
    assert streamer.take_output() == b"?"
    streamer.receive("<Idle|MPos:0.000,0.000,0.000|FS:0,0>", 0.01)
    assert streamer.take_output() == b"\x18"
    streamer.receive(BANNER, 0.02)
    assert streamer.take_output() == b"$I\n"
    streamer.receive("[VER:1.1h.20190825:wirewb-grbl-bender]", 0.03)
    streamer.receive("ok", 0.03)
    assert streamer.take_output() == b"$$\n"
    streamer.receive("$20=0", 0.035)
    streamer.receive("ok", 0.035)
    assert streamer.take_output() == b"?"
    streamer.receive("<Idle|MPos:0.000,0.000,0.000|FS:0,0>", 0.04)
    assert streamer.phase == "stream"
    return streamer


def test_no_soft_reset_while_the_machine_moves():
    streamer = GrblStreamer(LINES, len(BRACKET.steps))
    streamer.start(0.0)
    streamer.take_output()
    streamer.receive("<Run|MPos:1.000,0.000,0.000|FS:600,0>", 0.01)
    assert b"\x18" not in streamer.take_output()
    assert streamer.outcome.status == "refused" and "it is moving, so it is not reset" in streamer.outcome.message


def test_silent_board_is_reset_then_refused_without_banner():
    streamer = GrblStreamer(LINES, len(BRACKET.steps), probe_timeout=0.5, banner_timeout=1.0)
    streamer.start(0.0)
    streamer.tick(0.6)
    assert streamer.take_output() == b"?\x18"      # no status: reset anyway (the board may be booting)
    streamer.tick(1.7)
    assert streamer.outcome.status == "refused"
    assert "no Grbl welcome banner within 1.0 s" in streamer.outcome.message


def test_another_machine_is_refused_by_its_build_info():
    streamer = GrblStreamer(LINES, len(BRACKET.steps), build_info="wirewb-grbl-bender")
    streamer.start(0.0)
    streamer.receive("<Idle|MPos:0.000,0.000,0.000|FS:0,0>", 0.01)
    streamer.receive(BANNER, 0.02)
    streamer.receive("[VER:1.1h.20190825:laser-cutter]", 0.03)
    streamer.receive("ok", 0.03)
    assert streamer.outcome.status == "refused"
    assert "identifies as 'laser-cutter'" in streamer.outcome.message
    assert not any(line.data in streamer.take_output() for line in LINES)


def test_alarm_at_connect_is_refused():
    streamer = GrblStreamer(LINES, len(BRACKET.steps))
    streamer.start(0.0)
    for text in ("<Idle|MPos:0,0,0|FS:0,0>", BANNER, "[VER:1.1h.20190825:x]", "ok", "$20=0", "ok",
                 "<Alarm|MPos:0,0,0|FS:0,0>"):
        streamer.receive(text, 0.01)
    assert streamer.outcome.status == "refused" and "alarm state" in streamer.outcome.message


def test_send_response_keeps_one_line_in_flight_and_confirms_steps_at_g4():
    streamer = connected()
    sent = streamer.take_output()
    assert sent == LINES[0].data
    for index in range(len(LINES)):
        streamer.receive("ok", 0.1 + index * 0.001)
        out = streamer.take_output()
        if index + 1 < len(LINES):
            assert out == LINES[index + 1].data
        # a step counts as made only once its G4 P0 (or M0) was answered
        done = [line.step for line in LINES[:index + 1] if line.ack_done]
        assert streamer.last_step == (done[-1] if done else -1)
    assert streamer.phase == "finish" and streamer.outcome is None
    streamer.tick(1.0)
    streamer.receive("<Idle|MPos:0,0,0|FS:0,0>", 1.0)
    assert streamer.outcome.status == "done" and streamer.outcome.last_step == len(BRACKET.steps) - 1


def test_character_counting_fills_but_never_overflows_the_127_usable_bytes():
    streamer = connected(character_counting=True)
    in_flight, peak = [], 0
    sent = streamer.take_output()
    cursor = 0
    for step in range(len(LINES) + 1):
        while sent:
            line = LINES[cursor]
            assert sent.startswith(line.data)
            in_flight.append(len(line.data))
            sent, cursor = sent[len(line.data):], cursor + 1
        peak = max(peak, sum(in_flight))
        assert sum(in_flight) <= 127
        if not in_flight:
            break
        in_flight.pop(0)
        streamer.receive("ok", 0.1 + step * 0.001)
        sent = streamer.take_output().replace(b"?", b"")
    assert cursor == len(LINES) and peak > 100      # it really uses the buffer


def test_status_polls_stay_at_or_below_5_hz():
    streamer = connected(poll_interval=0.05)        # asking for 20 Hz still gets 5 Hz
    streamer.take_output()
    polls = 0
    for tick in range(1, 301):                        # 3 s in 10 ms ticks
        now = 0.04 + tick * 0.01
        streamer.tick(now)
        streamer.receive("<Run|MPos:0,0,0|FS:600,0>", now)
        polls += streamer.take_output().count(b"?")
    assert 14 <= polls <= 16


def test_error_stops_with_hold_then_reset_and_names_line_and_step():
    streamer = connected()
    streamer.take_output()
    for _ in range(4):                                # G21, G91, feed, G4 P0 (step 0 made)
        streamer.receive("ok", 0.1)
    streamer.take_output()
    streamer.receive("error:20", 0.2)                 # the bend line of step 1
    assert streamer.take_output() == b"!"
    streamer.receive("<Hold:0|MPos:0,0,0|FS:0,0>", 0.3)
    assert streamer.take_output() == b"\x18"          # soft reset only once stopped
    streamer.receive(BANNER, 0.4)
    outcome = streamer.outcome
    assert outcome.status == "fault" and outcome.last_step == 0 and outcome.resume_from == 1
    assert "line 5 'G1 X98.700 F3000' (step 1) with error:20 (Unsupported or invalid g-code" in outcome.message
    assert "resume with --resume-from 1" in outcome.message


def test_error_in_mid_step_warns_that_the_step_may_be_partly_made():
    streamer = connected()
    for _ in range(5):                                # ... and the bend's out move of step 1
        streamer.receive("ok", 0.1)
    streamer.receive("error:33", 0.2)
    streamer.receive("<Hold:0|MPos:0,0,0|FS:0,0>", 0.3)
    streamer.receive(BANNER, 0.4)
    assert "step 1 may be partly made (1 of its lines" in streamer.outcome.message


def test_alarm_and_mid_job_banner_are_faults_with_the_last_confirmed_step():
    streamer = connected()
    for _ in range(4):
        streamer.receive("ok", 0.1)
    streamer.receive("ALARM:1", 0.2)
    assert streamer.outcome.status == "fault" and streamer.outcome.resume_from == 1
    assert "ALARM:1 (Hard limit triggered" in streamer.outcome.message
    assert b"\x18" not in streamer.take_output()      # an alarm is for the operator to inspect

    streamer = connected()
    for _ in range(4):
        streamer.receive("ok", 0.1)
    streamer.receive(BANNER, 0.2)
    assert streamer.outcome.status == "fault"
    assert "reset itself in mid-job" in streamer.outcome.message and "confirmed is 0" in streamer.outcome.message


def test_silence_is_a_fault():
    streamer = connected(silence_timeout=0.5)
    streamer.tick(0.3)
    assert streamer.outcome is None
    streamer.tick(0.6)
    assert streamer.outcome.status == "fault" and "silent for 0.5 s" in streamer.outcome.message


def test_program_pause_asks_the_operator_then_cycle_starts():
    streamer = connected()
    for _ in range(len(LINES) - 2):                   # everything up to the M0
        streamer.receive("ok", 0.1)
    streamer.take_output()
    streamer.receive("<Hold:0|MPos:0,0,0|FS:0,0>", 0.5)
    assert streamer.needs_operator.startswith("cut the wire and reload")
    streamer.operator_done(0.52)
    assert streamer.take_output() == b"~"
    streamer.receive("<Hold:0|MPos:0,0,0|FS:0,0>", 0.55)   # a report sent before the ~ arrived
    assert not streamer.needs_operator
    streamer.receive("ok", 0.6)                       # M0 answers after the cycle start
    assert streamer.last_step == len(BRACKET.steps) - 1


def test_user_pause_resume_and_abort():
    streamer = connected()
    streamer.take_output()
    streamer.pause()
    assert streamer.take_output() == b"!"
    streamer.receive("<Hold:0|MPos:0,0,0|FS:0,0>", 0.2)
    assert not streamer.needs_operator                # the user's own hold is no program pause
    streamer.resume(0.25)
    assert streamer.take_output() == b"~"
    streamer.abort(0.3)
    assert streamer.take_output() == b"!"
    streamer.receive("<Hold:1|MPos:0,0,0|FS:0,0>", 0.35)
    assert streamer.take_output() == b""              # still decelerating: no reset yet
    streamer.receive("<Hold:0|MPos:0,0,0|FS:0,0>", 0.4)
    assert streamer.take_output() == b"\x18"
    streamer.receive(BANNER, 0.5)
    assert streamer.outcome.status == "aborted" and streamer.outcome.resume_from == 0


def ascii_lines():
    return [Line("HS", -1, b"HS\n", seconds=0.05),
            Line("F20", 0, b"F20\n", ack=r"^feeding", ack_done=False, seconds=1.0),
            Line("B90", 1, b"B90\n", ack=r"^Current Angle:", ack_done=True, seconds=2.0),
            Line("", 2, pause=True)]


def test_line_streamer_waits_for_acks_and_times_what_it_cannot_confirm():
    streamer = LineStreamer(ascii_lines(), 3, ack_timeout=0.5)
    streamer.start(0.0)
    assert streamer.take_output() == b"HS\n"
    streamer.tick(0.04)
    assert streamer.take_output() == b""              # HS prints nothing: wait its time
    streamer.tick(0.06)
    assert streamer.take_output() == b"F20\n"
    streamer.receive("feeding", 0.1)                  # receipt only: the feed takes 1 s
    streamer.tick(1.05)
    assert streamer.take_output() == b""
    streamer.tick(1.11)
    assert streamer.take_output() == b"B90\n" and streamer.last_step == 0
    streamer.receive("bending", 1.2)
    streamer.receive("Current Angle: 90", 2.0)
    assert streamer.last_step == 1 and streamer.needs_operator.startswith("cut the wire")
    streamer.operator_done(2.1)
    outcome = streamer.outcome
    assert outcome.status == "done" and not outcome.confirmed
    assert "completion is timed, not confirmed" in outcome.message


def test_line_streamer_fault_when_the_firmware_does_not_answer():
    streamer = LineStreamer(ascii_lines()[1:], 3, ack_timeout=0.5)
    streamer.start(0.0)
    streamer.tick(1.6)
    assert streamer.outcome.status == "fault"
    assert "no reply from the firmware to line 1 'F20' (step 0) within 1.5 s" in streamer.outcome.message
    assert streamer.outcome.resume_from == 0


def test_line_streamer_paces_single_bytes():
    lines = [Line("feed 20", 0, bytes([126, 20])), Line("end", -1, bytes([127]), seconds=3.0)]
    streamer = LineStreamer(lines, 1, byte_interval=0.1)
    streamer.start(0.0)
    written = [streamer.take_output()]
    for tick in range(1, 6):
        streamer.tick(tick * 0.1 + 1e-6)
        written.append(streamer.take_output())
    assert written[:4] == [bytes([126]), bytes([20]), bytes([127]), b""]
    streamer.tick(3.3)
    assert streamer.outcome.status == "done" and not streamer.outcome.confirmed


def test_line_streamer_pause_stops_after_the_current_command_and_resumes_later():
    streamer = LineStreamer(ascii_lines()[1:3], 3, ack_timeout=0.5)
    streamer.start(0.0)
    assert streamer.take_output() == b"F20\n"
    streamer.pause()
    streamer.receive("feeding", 0.1)
    streamer.tick(1.2)                                # the feed is over: nothing new while paused
    assert streamer.take_output() == b"" and streamer.last_step == 0
    streamer.resume(10.0)
    assert streamer.take_output() == b"B90\n"
    streamer.tick(11.0)                               # deadlines count from the resume
    assert streamer.outcome is None
    streamer.receive("Current Angle: 90", 11.5)
    assert streamer.outcome.status == "done"


def test_a_slow_operator_is_not_a_silent_controller():
    streamer = connected(silence_timeout=2.0)
    for _ in range(len(LINES) - 2):
        streamer.receive("ok", 0.1)
    streamer.receive("<Hold:0|MPos:0,0,0|FS:0,0>", 0.5)
    streamer.operator_done(60.0)                       # a minute to cut and reload
    streamer.tick(60.1)
    assert streamer.outcome is None


@settings(max_examples=60, deadline=None)
@given(st.booleans(), st.lists(st.sampled_from(["ok", "status", "tick"]), min_size=1, max_size=400))
def test_status_reports_interleaved_with_oks_never_disturb_the_accounting(character_counting, script):
    """Whatever the order of oks, status reports and ticks, each line goes out once, in order."""
    streamer = connected(character_counting=character_counting, silence_timeout=1e9)
    written, unanswered, now = bytearray(), 0, 0.05
    script = script + ["ok"] * (2 * len(LINES))
    for event in script:
        now += 0.01
        written += streamer.take_output()
        sent_lines = written.replace(b"?", b"").count(b"\n")
        in_flight = sent_lines - unanswered
        if character_counting:
            pending = LINES[unanswered:sent_lines]
            assert sum(len(line.data) for line in pending) <= 127
        else:
            assert in_flight <= 1
        if event == "ok" and in_flight > 0:
            unanswered += 1
            streamer.receive("ok", now)
        elif event == "status":
            streamer.receive("<Run|MPos:0,0,0|FS:600,0>", now)
        else:
            streamer.tick(now)
    written += streamer.take_output()
    assert bytes(written.replace(b"?", b"")) == b"".join(line.data for line in LINES)
    streamer.tick(now + 0.3)
    streamer.receive("<Idle|MPos:0,0,0|FS:0,0>", now + 0.31)
    assert streamer.outcome.status == "done"


@pytest.mark.parametrize("character_counting", [False, True])
def test_idle_is_the_end_only_after_every_line_is_answered_and_polled_again(character_counting):
    """A slow controller reports Idle while lines still wait in its receive buffer, and a report
    can answer a poll sent before the last ok: neither ends the job."""
    streamer = connected(character_counting=character_counting)
    streamer.take_output()
    for index in range(len(LINES) - 1):
        streamer.receive("ok", 0.1)
        streamer.receive("<Idle|MPos:0,0,0|FS:0,0>", 0.1)
        assert streamer.outcome is None, "done with line %d unanswered" % (index + 2)
    streamer.receive("ok", 0.1)
    streamer.receive("<Idle|MPos:0,0,0|FS:0,0>", 0.11)
    assert streamer.outcome is None
    streamer.tick(1.0)
    assert streamer.take_output().endswith(b"?")
    streamer.receive("<Idle|MPos:0,0,0|FS:0,0>", 1.01)
    assert streamer.outcome.status == "done" and streamer.outcome.last_step == max(l.step for l in LINES)


def test_character_counting_never_streams_past_a_step_that_is_not_yet_confirmed():
    """Behind a G4 P0 Grbl parses nothing until motion stops: waiting for its ok costs nothing and
    keeps a fault to one uncertain step."""
    streamer = connected(character_counting=True)
    sent = streamer.take_output()
    assert sent == b"".join(line.data for line in LINES[:4])      # G21, G91, the feed, its G4 P0
    assert LINES[3].ack_done and LINES[3].step == 0
    for _ in range(3):
        streamer.receive("ok", 0.1)
    assert streamer.take_output() == b""
    streamer.receive("ok", 0.1)
    assert streamer.take_output() == b"".join(line.data for line in LINES[4:7])   # step 1 and its G4 P0


def test_line_streamer_names_the_command_in_flight_when_the_link_is_lost():
    streamer = LineStreamer(ascii_lines()[1:3], 3, ack_timeout=0.5)
    streamer.start(0.0)
    assert streamer.take_output() == b"F20\n"
    streamer.receive("feeding", 0.1)                  # received; the feed is under way
    streamer.link_lost("device disconnected")
    assert streamer.outcome.status == "fault" and streamer.outcome.uncertain_steps == (0,)
    assert "line 1 'F20' (step 0) was sent but never answered" in streamer.outcome.message
    assert "if step 0 was not made, resume with --resume-from 0 --checked" in streamer.outcome.message


def test_settings_report_is_checked_before_the_first_line():
    seen = []

    def check(report):
        seen.append(report)
        return (["$20=1, but soft limits must be off"] if "$20=1" in report else []), ["rates capped"]

    for soft_limits, refused in (("1", True), ("0", False)):
        streamer = GrblStreamer(LINES, len(BRACKET.steps), check_settings=check)
        streamer.start(0.0)
        for text in ("<Idle|MPos:0,0,0|FS:0,0>", BANNER, "[VER:1.1h.20190825:]", "ok", "$20=%s" % soft_limits,
                     "$110=500.000", "ok"):
            streamer.receive(text, 0.01)
        assert seen[-1] == "$20=%s\n$110=500.000" % soft_limits
        if refused:
            assert streamer.outcome.status == "refused" and "soft limits must be off" in streamer.outcome.message
            assert not any(line.data in streamer.take_output() for line in LINES)
        else:
            assert streamer.outcome is None and streamer.settings_notes == ["rates capped"]


def test_a_controller_without_settings_report_is_streamed_and_said():
    streamer = GrblStreamer(LINES, len(BRACKET.steps), check_settings=lambda report: ([], []))
    streamer.start(0.0)
    for text in ("<Idle|MPos:0,0,0|FS:0,0>", BANNER, "[VER:1.1h.20190825:]", "ok", "error:3",
                 "<Idle|MPos:0,0,0|FS:0,0>"):
        streamer.receive(text, 0.01)
    assert streamer.phase == "stream"
    assert "gave no $$ settings report (error:3)" in streamer.settings_notes[0]
