"""wirewb export / send on the command line: files written, errors exit 2 and leave files alone."""
import json
import os

import pytest

from grbl_emulator import GrblEmulator
from WireWorkbench.cli import main
from WireWorkbench.cli.export_cmd import export_all
from WireWorkbench.fabrication import bend_program, exporters

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HOOK = os.path.join(ROOT, "examples", "programs", "hook.json")
BRACKET = os.path.join(ROOT, "examples", "programs", "bracket.json")
GOLDEN = os.path.join(ROOT, "tests", "golden", "export")


def test_export_writes_the_golden_file(tmp_path, capsys):
    out = tmp_path / "hook.gcode"
    assert main(["export", HOOK, "--format", "grbl", "--out", str(out), "--no-header"]) == 0
    with open(os.path.join(GOLDEN, "hook-grbl.gcode"), encoding="ascii") as handle:
        assert out.read_text() == handle.read()
    assert "grbl for machine grbl-bender: 17 lines ->" in capsys.readouterr().out   # the arc: pin held once


def test_export_binary_and_machine_option(tmp_path):
    out = tmp_path / "hook.bin"
    assert main(["export", HOOK, "--format", "diwire-binary", "--machine", "diwire-original",
                 "--out", str(out)]) == 0
    assert out.read_bytes() == open(os.path.join(GOLDEN, "hook-diwire-binary.bin"), "rb").read()


def test_export_timestamp_only_when_asked(tmp_path):
    plain, stamped = tmp_path / "a.gcode", tmp_path / "b.gcode"
    main(["export", HOOK, "--format", "grbl", "--out", str(plain)])
    main(["export", HOOK, "--format", "grbl", "--out", str(stamped), "--timestamp"])
    assert "generated" not in plain.read_text()
    assert "(generated 20" in stamped.read_text() and stamped.read_text().count("\n") == plain.read_text().count("\n") + 1


@pytest.mark.parametrize("argv_tail,message", [
    (["--format", "fabmo", "--machine", "fabmo-diwire"], "step 3 (rotate): machine 'fabmo-diwire' cannot rotate"),
    (["--format", "grbl", "--machine", "no-such-bender"], "unknown machine profile 'no-such-bender'; known:"),
    (["--format", "lra"], "step 8"),
    (["--format", "htm", "--machine", "htm-3d-bender"], "step 4 (bend): 'b45' would make the sketch go on"),
])
def test_export_errors_exit_2_and_leave_the_file_alone(tmp_path, capsys, argv_tail, message):
    out = tmp_path / "keep.gcode"
    out.write_text("previous export\n")
    program = BRACKET
    if argv_tail[1] == "lra":
        data = json.load(open(BRACKET))
        data["steps"].append({"op": "feed", "length": 20.0})   # the cut (step 8) is now mid-program
        program = str(tmp_path / "two-wires.json")
        json.dump(data, open(program, "w"))
    assert main(["export", program, "--out", str(out)] + argv_tail) == 2
    err = capsys.readouterr().err
    assert err.startswith("wirewb export: error: ") and message in err and "Traceback" not in err
    assert out.read_text() == "previous export\n"
    assert sorted(os.listdir(tmp_path)) == sorted(["keep.gcode"] + (["two-wires.json"] if program != BRACKET else []))


def test_export_of_a_file_that_is_not_a_bend_program(tmp_path, capsys):
    other = tmp_path / "mesh.json"
    other.write_text('{"vertices": []}')
    assert main(["export", str(other), "--format", "grbl", "--out", str(tmp_path / "x.gcode")]) == 2
    assert 'is not a bend program (expected "format": "wirewb-bend-program")' in capsys.readouterr().err
    assert not (tmp_path / "x.gcode").exists()


def test_send_dry_run_replays_the_lines(capsys):
    assert main(["send", BRACKET, "--dry-run"]) == 0
    out = capsys.readouterr()
    assert "dry run: 40 lines would be sent; the replayed wire ends" in out.out
    report = dict(line.strip().split(": ", 1) for line in out.out.splitlines() if line.startswith("  "))
    assert float(report["end_point_error_mm"]) < 0.01
    assert "step 9/9" in out.err                         # the progress line


def test_send_to_the_emulator_and_resume_on_the_cli(capsys):
    program = bend_program.load(BRACKET)
    lines = exporters.job_lines(program, "grbl", "grbl-bender")
    first_of_step_4 = next(i for i, line in enumerate(lines) if line.step == 4)
    with GrblEmulator(error_at={first_of_step_4 + 3: 22}) as emulator:   # after $I and $$, 1-based
        assert main(["send", BRACKET, "--port", emulator.port, "--continue-at-cuts"]) == 2
    err = capsys.readouterr().err
    assert "error:22 (Feed rate has not yet been set" in err and "resume with --resume-from 4" in err
    with GrblEmulator() as emulator:
        assert main(["send", BRACKET, "--port", emulator.port, "--resume-from", "4", "--continue-at-cuts"]) == 0
        assert emulator.received[2:] == [line.text for line in exporters.job_lines(program, "grbl",
                                                                                  "grbl-bender", 4)]
    assert "made steps up to 8" in capsys.readouterr().out


def test_send_of_a_file_that_is_not_a_bend_program(tmp_path, capsys):
    other = tmp_path / "notes.json"
    other.write_text("[1, 2, 3]")
    assert main(["send", str(other), "--dry-run"]) == 2
    assert "is not a bend program" in capsys.readouterr().err


def test_send_bad_port_and_missing_arguments(capsys):
    assert main(["send", BRACKET, "--port", "/dev/wirewb-nowhere"]) == 2
    assert "serial port /dev/wirewb-nowhere does not exist" in capsys.readouterr().err
    assert main(["send", BRACKET]) == 2
    assert "give --port (see --list-ports), or --dry-run" in capsys.readouterr().err
    assert main(["send", "--list-ports"]) == 0


def test_export_all_for_the_demo(tmp_path):
    made = export_all(HOOK, str(tmp_path))
    # the stock HTM sketch cannot strike the arc (strokes such as 13 deg reach its uninitialised sign)
    assert set(made["files"]) == set(exporters.FORMATS) - {"htm"} and set(made["refused"]) == {"htm"}
    assert "would make the sketch go on to a second pin move" in made["refused"]["htm"]
    assert all(os.path.dirname(path) == str(tmp_path / "machine") for path in made["files"].values())
    assert made["dry_run"]["end_point_error_mm"] < 0.05
    bracket = export_all(BRACKET, str(tmp_path), "bracket")
    assert "fabmo" in bracket["refused"] and "cannot rotate" in bracket["refused"]["fabmo"]
