"""wirewb export / send on the command line: files written, errors exit 2 and leave files alone."""
import json
import os
import re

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


# -- which machine a file is made for (issue 12, item 6) ---------------------------------------

NATURAL_MACHINE = {"grbl": "grbl-bender", "fabmo": "fabmo-diwire", "diwire-ascii": "diwire-ascii",
                   "htm": "htm-3d-bender", "diwire-binary": "diwire-original", "lra": "tuneit-desktop"}


def planar_program(tmp_path, machine=""):
    """A planar wire every machine can make (bends the HTM sketch takes safely), naming ``machine``."""
    steps = [{"op": "feed", "length": 30.0}, {"op": "bend", "angle": 30.0}, {"op": "feed", "length": 40.0},
             {"op": "bend", "angle": -60.0}, {"op": "feed", "length": 25.0}, {"op": "cut"}]
    path = tmp_path / "planar.json"
    path.write_text(json.dumps({"format": "wirewb-bend-program", "version": 1, "name": "planar",
                                "units": {"length": "mm", "angle": "deg"}, "machine": machine,
                                "wire": {"material": "steel-3mm", "diameter": 3.0}, "steps": steps}))
    return str(path)


@pytest.mark.parametrize("format_name", sorted(NATURAL_MACHINE))
def test_export_of_a_program_naming_no_machine_uses_the_formats_own(tmp_path, capsys, format_name):
    out = tmp_path / ("out" + exporters.FORMATS[format_name][1])
    assert main(["export", planar_program(tmp_path), "--format", format_name, "--out", str(out)]) == 0
    said = capsys.readouterr().out
    machine = NATURAL_MACHINE[format_name]
    assert "%s for machine %s:" % (format_name, machine) in said and "the program names no machine" in said
    content = out.read_bytes() if exporters.MODULES[format_name].BINARY else out.read_text()
    back = exporters.parse_program(content, format_name, machine)
    assert [abs(round(s.angle)) for s in back.steps if s.op == "bend"] == [30, 60]   # HTM: -60 as z180, b60
    # the feed rollers' steps are not whole mm (30 mm comes back as 30.013 mm on the DIWires)
    gap_mm, gap_deg = (float(v) for v in re.search(r"ends ([\d.]+) mm and ([\d.]+) deg from the program's end",
                                                   said).groups())
    assert gap_mm < 0.05 and gap_deg < 0.01


@pytest.mark.parametrize("protocol,machine", [(None, "grbl-bender"), ("htm", "htm-3d-bender"),
                                              ("diwire-ascii", "diwire-ascii"),
                                              ("diwire-binary", "diwire-original")])
def test_send_of_a_program_naming_no_machine_uses_the_protocols_own(tmp_path, capsys, protocol, machine):
    argv = ["send", planar_program(tmp_path), "--dry-run"] + (["--protocol", protocol] if protocol else [])
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.startswith("machine %s: " % machine) and "  machine: %s\n" % machine in out
    report = dict(line.strip().split(": ", 1) for line in out.splitlines() if line.startswith("  "))
    assert float(report["end_point_error_mm"]) < 0.05      # roller steps, as in the export above


def test_fabmo_export_of_a_grbl_bender_program_carries_fabmo_diwire_calibration(tmp_path, capsys):
    """The hook names grbl-bender (springback 1.08 x + 1.5 deg), which speaks grbl: the FabMo file is
    made for fabmo-diwire and over-bends by fabmo-diwire's springback, not by grbl-bender's."""
    out = tmp_path / "hook.g"
    assert main(["export", HOOK, "--format", "fabmo", "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "fabmo for machine fabmo-diwire:" in said
    assert "the program's machine grbl-bender speaks grbl" in said and "springback of fabmo-diwire" in said
    assert out.read_text() == exporters.export_program(bend_program.load(HOOK), "fabmo", "fabmo-diwire")
    pins = [float(line.split("X")[1].split()[0]) for line in out.read_text().splitlines()
            if line.startswith("G1 X")]
    assert pins[-1] == pytest.approx(-60.0)                  # the hook's last bend, as designed
    forced = tmp_path / "forced.g"
    assert main(["export", HOOK, "--format", "fabmo", "--machine", "grbl-bender", "--out", str(forced)]) == 0
    assert "machine chosen: --machine; springback of grbl-bender applied (scale 1.08" in capsys.readouterr().out
    assert "G1 X-66.300" in forced.read_text()                # 1.08 * 60 + 1.5


def test_whole_unit_firmwares_carry_the_rounding_remainder(tmp_path, monkeypatch, capsys):
    """25.5 mm feeds and -15.5 / +15.5 deg bends on the HTM sketch (whole mm and degrees): read
    back from the file's own text, the fed length and the bend angles summed up to any command stay
    within half a unit of the program's, so the wire's end stays within the machine's resolution."""
    base = json.load(open(os.path.join(ROOT, "resources", "profiles", "machines", "htm-3d-bender.json")))
    base["exporters"]["htm"]["sign_initialised"] = True
    (tmp_path / "machines").mkdir()
    (tmp_path / "machines" / "htm-fixed.json").write_text(json.dumps(dict(base, name="htm-fixed")))
    monkeypatch.setenv("WIREWB_PROFILES", str(tmp_path))
    steps = []
    for k in range(24):
        steps += [{"op": "feed", "length": 25.5}, {"op": "bend", "angle": -15.5 if k % 3 else 15.5}]
    steps.append({"op": "feed", "length": 25.5})
    path = tmp_path / "halves.json"
    path.write_text(json.dumps({"format": "wirewb-bend-program", "version": 1, "machine": "htm-fixed",
                                "units": {"length": "mm", "angle": "deg"}, "steps": steps}))
    out = tmp_path / "halves.txt"
    assert main(["export", str(path), "--format", "htm", "--out", str(out)]) == 0
    commands = [line for line in out.read_text().splitlines() if line[:1] in "fb"]
    exact = {"f": 0.0, "b": 0.0}
    sent = {"f": 0, "b": 0}
    design = iter((s["op"][0], s.get("length", s.get("angle"))) for s in steps)
    for command in commands:
        letter, value = command[0], int(command[1:])
        kind, designed = next(design)
        assert kind == letter
        exact[letter] += designed
        sent[letter] += value
        assert abs(sent[letter] - exact[letter]) <= 0.5, command
    assert {command[1:] for command in commands} >= {"25", "26", "-15", "-16", "16"}   # not all one way
    assert sent["f"] == pytest.approx(25.5 * 25, abs=0.5) and abs(sent["b"] - exact["b"]) <= 0.5
    gap = float(capsys.readouterr().out.split("the file read back ends ")[1].split(" mm")[0])
    rounded_each = sum(round(s.get("length", 0)) for s in steps)
    assert gap < 3.0 and abs(rounded_each - 25.5 * 25) > 10   # rounding each feed alone would lose 12.5 mm
