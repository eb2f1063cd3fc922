"""The wires stage of `wirewb planar` (Miguel 4.3, 4.4, 5.1): options, report keys, files.

Adds --machine, --torque-fraction and --cut ID:S to `wirewb planar`; after a
stable layering, builds the target shapes, preload and rest shapes
(planar/wires.py), builds each wire's bend program and plays it on the
machine's simulator (tuneit.planar_wires.machine_bending_of: the report says per
wire whether the machine makes it as designed or which points must be tuned,
report.machine_bending_lines), and gives DIR/wires/<id>.svg, DIR/wires/<id>.dxf
and DIR/programs/<id>.json (wire_files) to be written with the design, all or none.
``--machine none`` skips the stage (layering only).
"""
import os

from ..errors import WireWBError
from ..fileio import json_text, write_all
from ..planar import made_wires as wires_of
from ..planar.forces import DEFAULT_TORQUE_FRACTION
from ..planar.report import machine_bending_lines
from ..profiles import load_machine
from ..tuneit.planar_wires import machine_bending_of

DEFAULT_MACHINE = "diwire"


def add_arguments(parser):
    parser.add_argument("--machine", default=DEFAULT_MACHINE,
                        help="machine whose minimum feed, largest bend and springback the wires must "
                             "meet (default diwire: l_min 15 mm); 'none' stops after the layering")
    parser.add_argument("--torque-fraction", type=float, default=DEFAULT_TORQUE_FRACTION, metavar="F",
                        help="t_max as a fraction of the material's plastic limit (default 0.6; the "
                             "paper's 0.3, 0.6, 1.0)")
    parser.add_argument("--cut", action="append", default=[], metavar="ID:S",
                        help="cut closed wire ID at arc length S mm (from its first target point) "
                             "instead of the middle of its longest stretch; repeat per wire")


def parse_cuts(texts):
    cuts = {}
    for text in texts:
        try:
            wire, length = text.split(":")
            cuts[int(wire)] = float(length)
        except ValueError:
            raise WireWBError("--cut takes ID:S, a contour id and an arc length in mm, e.g. 3:120; "
                              "got '%s'" % text) from None
    return cuts


def wires_stage(structure, layering_result, material, friction, window_mm, machine_name,
                torque_fraction, cut_texts, progress=None):
    """(report keys, WiresResult or None, machine, the wires' bend programs: machine_bending_of's);
    the keys say why when no wire is made."""
    cuts = parse_cuts(cut_texts)
    if machine_name == "none":
        return {"wires": [], "wires_skipped": "--machine none"}, None, None, None
    machine = load_machine(machine_name)
    if not layering_result.stable:
        return {"wires": [], "wires_skipped": "the layering found no stable order"}, None, machine, None
    selected = structure.subset([c.id for c in layering_result.structure.contours])
    try:
        result = wires_of.build_wires(selected, layering_result, material, machine, friction, window_mm,
                                      torque_fraction, cuts, progress=progress)
    except WireWBError as exc:
        if cuts or "torque-fraction" in str(exc):
            raise
        return {"wires": [], "wires_error": str(exc), "holds": {"stable": False, "reasons": [str(exc)]}}, \
            None, machine, None
    keys = wires_of.report_entries(result, layering_result, material)
    keys["torque_fraction"] = torque_fraction
    programs = machine_bending_of(keys, result, machine, material)
    return keys, result, machine, programs


def wire_files(result, report, material, programs, out_dir):
    """{path: content} of DIR/wires/<id>.svg, .dxf and DIR/programs/<id>.json (``programs``:
    wires_stage's), for fileio.write_all with make_folders; their names go into report["wires"]."""
    from ..fabrication import rest_templates
    if programs is None:    # the machine cannot feed or bend a wire: no program to write
        raise WireWBError(report["machine_bending_skipped"])
    files = {}
    for entry in report["wires"]:
        rest = result.rests[entry["id"]]
        title = "contour %d rest shape, %.0f mm, %d bends" % (entry["id"], entry["length"], entry["bends"])
        entry["files"] = {"svg": "wires/%d.svg" % entry["id"], "dxf": "wires/%d.dxf" % entry["id"]}
        files[os.path.join(out_dir, entry["files"]["svg"])] = rest_templates.svg(rest, title, material.diameter_mm)
        files[os.path.join(out_dir, entry["files"]["dxf"])] = rest_templates.dxf(rest, title, material.diameter_mm)
        if entry["id"] in programs:
            entry["files"]["program"] = "programs/%d.json" % entry["id"]
            path = os.path.join(out_dir, entry["files"]["program"])
            files[path] = json_text(programs[entry["id"]].to_json(), path)
    return files


def print_summary(report):
    if "holds" not in report:
        if report.get("wires_skipped"):
            print("wires: not made (%s)" % report["wires_skipped"])
        return
    if report.get("wires_error"):
        print("wires: NOT made: %s" % report["wires_error"])
        return
    margin = report["margin"]
    print("wires: %s; gravity factor %.2f (worst orientation), rigid margin %s; %d wires -> wires/, programs/"
          % ("hold" if report["stable"] else "do NOT hold", report["gravity_factor"],
             "infinite" if margin is None else "%.3g" % margin, len(report["wires"])))
    for entry in report["wires"]:
        print("  contour %d: %.0f mm, %d bends, rest angles up to %.1f deg, cut gap %.1f mm, "
              "%.0f%% of the plastic limit" % (entry["id"], entry["length"], entry["bends"],
                                               entry["max_rest_angle"], entry["cut_gap"],
                                               100 * entry["max_torque_ratio"]))
    for entry in report["wires"]:
        if entry.get("repaired"):
            print("  REPAIRED: %s" % entry["repaired"])
        if entry["refused"]:
            print("  REFUSED: %s" % entry["refused"])
    for line in machine_bending_lines(report):
        print("  " + line)
    for reason in report["holds"]["reasons"]:
        print("  not stable: %s" % reason)
    for change in report["holds"].get("inactivated", []):
        print("  note: %s" % change["reason"])


def demo_summary(report, folder):
    """[{id, refused, program, svg, dxf}] of the wires a planar run wrote into folder (no program
    for a refused wire)."""
    return [{"id": entry["id"], "refused": entry["refused"],
             **{key: os.path.join(folder, path) for key, path in entry["files"].items()}}
            for entry in report["wires"] if "files" in entry]


def holding_stage(out_dir, results):
    """Demo: a 400 mm sphere cut by 4 planes (planar/generate.py), layered, its wires made and
    checked: the case that holds (the 100 mm example is too small for 15 mm feeds)."""
    import numpy as np
    from ..geometry.structure import Plane
    from ..planar import layering
    from ..planar.generate import ellipsoid_structure
    from ..profiles import load_material
    material, machine = load_material("steel-3mm"), load_machine(DEFAULT_MACHINE)
    cap = np.array([1.0, 1.0, 1.0]) / np.sqrt(3)
    planes = [Plane((0, 0, 0), n) for n in ((0, 0, 1), (1, 0, 0), (0, 1, 0))] + [Plane(cap * 60.0, cap)]
    structure = ellipsoid_structure((200.0, 200.0, 200.0), planes, 128)
    layered, friction, window = layering.solve_for_material(structure, material)
    keys, wires, _, programs = wires_stage(structure, layered, material, friction, window, machine.name,
                                           DEFAULT_TORQUE_FRACTION, [])
    folder = os.path.join(out_dir, "holding")
    report = {"stable": keys["holds"]["stable"], "assembly_order": layered.assembly_order, **keys,
              "timings": dict(layered.timings, **(wires.timings if wires else {}))}
    files = wire_files(wires, report, material, programs, folder) if wires is not None else {}
    path = os.path.join(folder, "report.json")
    write_all(dict(files, **{path: json_text(report, path)}), make_folders=True)
    print_summary(report)
    results["holding"] = {"report": os.path.join(folder, "report.json"), "stable": report["stable"],
                          "gravity_factor": report["gravity_factor"], "margin": report["margin"],
                          "wires": demo_summary(report, folder)}
