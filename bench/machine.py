"""Machine programs and the serial link: export cost, streaming modes, and CLI transcripts.

Run: PYTHONPATH=. /usr/bin/python3 bench/machine.py   (writes bench/RESULTS-machine.md)

1. Export: every format for a Tune-It-sized 3D wire (40 segments, strike-bent arcs,
   Tune-It 6.1 limits), timed against replaying the same program (the baseline).
2. Streaming to the Grbl emulator (tests/grbl_emulator.py) over a real pseudo-terminal:
   send-response vs character counting, each with and without the G4 P0 step sync,
   ratio against the default (send-response with sync).  A pty has no baud-rate
   delay, so the figures show the protocols' round trips, not a USB link's.
3. Completion time of the original DIWire firmware: the exporter's estimate (from the
   firmware's step counts and delays) against the independent firmware model of the tests
   (tests/firmware_models.py) and against the estimate before issue 14, on arcs of growing
   angle (more stored bytes), with the growth exponent of the time in the bytes.
4. Transcripts of `wirewb send --dry-run` and of `wirewb send` to the emulator.
"""
import dataclasses
import math
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests"))

from firmware_models import OriginalDiwire  # noqa: E402
from grbl_emulator import GrblEmulator  # noqa: E402
from growth import exponent  # noqa: E402
from WireWorkbench.errors import WireWBError  # noqa: E402
from WireWorkbench.fabrication import bend_program, exporters, serial_link  # noqa: E402
from WireWorkbench.fabrication.bend_program import BendProgram, Step  # noqa: E402
from WireWorkbench.profiles import load_machine  # noqa: E402

HOOK = os.path.join(ROOT, "examples", "programs", "hook.json")
REPEATS = 20
LATENCY = 0.004   # reply delay of a USB serial adapter (FTDI's latency timer is 1 to 16 ms)


def tuneit_sized_wire(segments=40):
    """A 3D wire of the size Tune-It fits (tens of lines and arcs): feeds, bends, rotations, arcs."""
    steps = []
    for index in range(segments):
        steps.append(Step("feed", length=15.0 + (index % 5) * 3.0))
        if index % 3 == 2:
            steps.append(Step("rotate", angle=(-1) ** index * 35.0))
        if index % 4 == 3:
            steps.append(Step("arc", length=16.0, angle=40.0, method="strike"))
        else:
            steps.append(Step("bend", angle=(-1) ** index * (20.0 + index % 7 * 9.0)))
    steps.append(Step("feed", length=20.0))
    steps.append(Step("cut"))
    return BendProgram(steps=steps, machine="grbl-bender", name="tuneit-sized")


def best_of(function, repeats=REPEATS):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def export_rows(program):
    baseline = best_of(lambda: bend_program.replay(program))
    rows = [("replay (baseline)", "-", "%.2f" % (baseline * 1e3), "1.00")]
    machines = {"grbl": "grbl-bender", "fabmo": "grbl-bender", "diwire-ascii": "diwire-ascii",
                "htm": "htm-3d-bender", "diwire-binary": "diwire-original", "lra": "grbl-bender"}
    for format_name, machine_name in machines.items():
        machine = load_machine(machine_name)
        if format_name == "fabmo":
            continue   # the FabMo DIWire has no rotation axis: this 3D wire is refused
        try:
            output = exporters.export_program(program, format_name, machine)
        except WireWBError as exc:   # report, not abort, a format the wire does not fit
            rows.append((format_name, "refused: %s" % exc, "-", "-"))
            continue
        seconds = best_of(lambda: exporters.export_program(program, format_name, machine))
        size = "%d bytes" % len(output) if isinstance(output, bytes) else "%d lines" % output.count("\n")
        rows.append((format_name, size, "%.2f" % (seconds * 1e3), "%.2f" % (seconds / baseline)))
    return rows


def machine_with_sync(sync):
    machine = load_machine("grbl-bender")
    block = dict(machine.extra["exporters"]["grbl"], sync_each_step=sync)
    return dataclasses.replace(machine, extra=dict(machine.extra, exporters={"grbl": block}))


def stream_rows(program):
    rows, baseline = [], None
    for sync in (True, False):
        machine = machine_with_sync(sync)
        lines = exporters.job_lines(program, "grbl", machine)
        for counting in (False, True):
            times = []
            for _ in range(3):
                with GrblEmulator(move_seconds=0.001, reply_latency=LATENCY) as emulator:
                    start = time.perf_counter()
                    outcome = serial_link.send(program, machine, emulator.port, character_counting=counting,
                                               operator=lambda message: True)
                    times.append(time.perf_counter() - start)
                    assert outcome.status == "done"
                    assert emulator.received == ["$I", "$$"] + [line.text for line in lines]   # identity, settings
                    assert emulator.overflowed == 0
            seconds = min(times)
            baseline = baseline or seconds
            rows.append(("character counting" if counting else "send-response",
                         "on" if sync else "off", len(lines), seconds, len(lines) / seconds, seconds / baseline))
    return rows


def previous_estimate(lines):
    """The estimate before issue 14: per-unit rates, 0.1 s a command, no per-byte or approach time."""
    rate = {"feed": 0.018, "bend": 0.024, "rotate": 0.0112}
    body = [line.text.split() for line in lines if line.data and line.text != "end"]
    return 1.0 + sum(abs(int(value)) * rate[op] + 0.1 for op, value in body) + 50 * rate["feed"]


def binary_timing_rows():
    rows = []
    machine = load_machine("diwire-original")
    for angle in (45, 90, 180, 270):
        length = 20.0 * math.radians(angle)
        program = BendProgram(steps=[Step("feed", length=60.0),
                                     Step("arc", length=length, angle=angle, method="interpolated"),
                                     Step("feed", length=20.0), Step("bend", angle=-60.0), Step("feed", length=15.0)])
        lines = exporters.job_lines(program, "diwire-binary", machine)
        model = OriginalDiwire()
        for byte in b"".join(line.data for line in lines):
            model.burst([byte])
        estimate = next(line.seconds for line in lines if line.text == "end")
        stored = sum(len(line.data) for line in lines) - 1
        rows.append((angle, stored, previous_estimate(lines), estimate, model.seconds))
    return rows


def cli(args):
    result = subprocess.run([os.path.join(ROOT, "wirewb")] + args, capture_output=True, text=True, timeout=60)
    return result


def transcripts():
    dry = cli(["send", "examples/programs/hook.json", "--dry-run"])
    with GrblEmulator() as emulator:
        sent = cli(["send", "examples/programs/hook.json", "--port", emulator.port, "--continue-at-cuts", "--verbose"])
        received = len(emulator.received)
    traffic = sent.stderr.replace(emulator.port, "/dev/pts/N").splitlines()
    shown = traffic[:24] + ["... (%d more lines of traffic) ..." % (len(traffic) - 40)] + traffic[-16:]
    return dry, sent, shown, received


def main():
    os.chdir(ROOT)
    program = tuneit_sized_wire()
    export = export_rows(program)
    stream = stream_rows(program)
    timing = binary_timing_rows()
    dry, sent, traffic, received = transcripts()
    out = ["# Machine programs and the serial link: measurements and transcripts", "",
           "Written by `PYTHONPATH=. /usr/bin/python3 bench/machine.py` (one run, this machine, 2 cores).", "",
           "## Export (best of %d runs each)" % REPEATS, "",
           "Input: a Tune-It-sized 3D wire, %d steps (40 segments: feeds, bends, rotations, strike-bent arcs), "
           "%.0f mm of wire. Baseline: replaying the same program (bend_program.replay)."
           % (len(program.steps), program.total_length()), "",
           "| format | output | time (ms) | ratio to replay |", "|---|---|---|---|"]
    out += ["| %s | %s | %s | %s |" % row for row in export]
    out += ["", "The FabMo DIWire is a 2D bender without rotation axis: this 3D wire is refused there "
            "(tested in tests/test_wirewb_export_formats.py).", "",
            "## Streaming to the Grbl emulator over a pseudo-terminal (best of 3)", "",
            ("Same wire; every motion takes 1 ms in the emulator and every reply arrives %.0f ms late, as "
             "through a USB serial adapter's latency timer; the emulator checks that it received "
             "every line once, in order, with no byte dropped from its 127-byte buffer. Baseline: "
             "send-response with the G4 P0 step sync (the default, which makes every step confirmable)."
             % (LATENCY * 1e3)), "",
            "| streaming | step sync | lines | time (s) | lines/s | ratio to default |", "|---|---|---|---|---|---|"]
    out += ["| %s | %s | %d | %.3f | %.0f | %.2f |" % row for row in stream]
    out += ["", "## Completion time on the original DIWire firmware", "",
            "The hook's shape (feed 60, an arc of radius 20 mm in 5 deg pieces, feed 20, bend -60, feed 15) "
            "with arcs of growing angle. The firmware reports nothing when it is done, so the sender tells "
            "the operator to cut after the estimate. Model: tests/firmware_models.py, written from "
            "Arduino.txt (100 ms per stored index, 220 approach steps each way, ducks, the eject). "
            "Times from the end marker to the end of the eject.", "",
            "| arc (deg) | stored bytes | estimate before (s) | estimate (s) | firmware model (s) | "
            "estimate / model |", "|---|---|---|---|---|---|"]
    out += ["| %d | %d | %.1f | %.1f | %.1f | %.3f |" % (row + (row[3] / row[4],)) for row in timing]
    out += ["", "Growth exponent of the model's time in the stored bytes: %.2f (estimate: %.2f). Memory: "
            "the firmware stores at most 300 bytes, so larger programs are refused."
            % (exponent([r[1] for r in timing], [r[4] for r in timing]),
               exponent([r[1] for r in timing], [r[3] for r in timing]))]
    out += ["", "## Transcript: dry run", "", "    $ ./wirewb send examples/programs/hook.json --dry-run"]
    out += ["    " + line for line in (dry.stdout + dry.stderr).splitlines()]
    out += ["", "(exit status %d)" % dry.returncode, "",
            "## Transcript: send to the Grbl emulator", "",
            "    $ ./wirewb send examples/programs/hook.json --port /dev/pts/N --continue-at-cuts --verbose"]
    out += ["    " + line for line in traffic]
    out += ["    " + line for line in sent.stdout.splitlines()]
    out += ["", "(exit status %d; the emulator received %d lines: $I and the %d lines of the job)"
            % (sent.returncode, received, received - 1), ""]
    with open(os.path.join(ROOT, "bench", "RESULTS-machine.md"), "w", encoding="utf-8") as handle:
        handle.write("\n".join(out))
    print("\n".join(out))


if __name__ == "__main__":
    main()
