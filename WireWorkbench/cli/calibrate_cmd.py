"""wirewb calibrate: machine and material profiles from measurements (Miguel 5.1, 5.2; Tune-It 3.1).

springback (single bends), interpolated (arcs fed past a held pin: radius against
pin angle) and strike (strike-bent arcs: steady radius against the pin angle of
every strike): a machine profile for one machine and wire, named MACHINE-MATERIAL
(calibrate it again with --machine MACHINE-MATERIAL to add the other models);
stiffness and friction: a material profile, named MATERIAL-calibrated.  Both go
to the user's profile folder (WIREWB_PROFILES or ~/.wirewb/profiles), where they
shadow nothing built in and are found by name by every command.
"""
import dataclasses
import os

from ..fabrication import arc_springback, calibration
from ..fabrication.single_bend import springback
from ..fileio import write_json
from ..profiles import load_machine, load_material, profile_data, user_folder

ARC_KINDS = {
    "interpolated": "CSV pin_deg,radius_mm: the pin held at each angle, a long length fed past it, the radius "
                    "of the steady arc measured",
    "strike": "CSV pin_deg,radius_mm: a long series of strikes at each pin angle, L_in fed between them, the "
              "radius of the steady part measured",
}


def add_parser(subparsers):
    parser = subparsers.add_parser("calibrate", help="fit springback, bending stiffness or friction "
                                   "from measurements into a profile",
                                   description=__doc__.splitlines()[0])
    kinds = parser.add_subparsers(dest="kind", required=True)
    spring = kinds.add_parser("springback", help="CSV commanded_deg,measured_deg -> machine profile")
    spring.add_argument("--machine", required=True)
    stiff = kinds.add_parser("stiffness", help="CSV frame,load_g,x_mm,y_mm[,permanent_set_mm] of a "
                             "cantilever -> k_b (eq. 13) and the plastic limit")
    stiff.add_argument("--set-tolerance", type=float, default=calibration.SET_TOLERANCE_MM, metavar="MM",
                       help="permanent set above which a frame is past the plastic limit")
    kinds.add_parser("friction", help="CSV angle_deg of sliding tilt angles -> mu = tan(alpha)")
    for kind, text in ARC_KINDS.items():
        arc = kinds.add_parser(kind, help=text + " -> machine profile")
        arc.add_argument("--machine", required=True)
        if kind == "strike":
            arc.add_argument("--increment", type=float, default=None, metavar="MM",
                             help="feed between the measured strikes (default: the profile's strike_increment_mm)")
    for sub in kinds.choices.values():
        sub.add_argument("measurements", metavar="MEASUREMENTS.csv")
        sub.add_argument("--material", required=True, help="the wire measured (its profile is the base)")
        sub.add_argument("--name", default=None, help="name of the profile written")
        sub.set_defaults(run=run)


def _write(kind, name, data):
    folder = user_folder(kind)
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, name + ".json")
    data = dict(data, name=name)
    write_json(data, path)
    return path


def _arc_block(args, machine, data):
    """The measured table into data["arc_springback"][kind]; the model built from it (validated)."""
    columns = calibration.read_columns(args.measurements, ("pin_deg", "radius_mm"))
    block = {"pin_deg": columns["pin_deg"], "radius_mm": columns["radius_mm"]}
    if args.kind == "strike" and args.increment is not None:
        block["increment_mm"] = args.increment
    arcs = dict(data.get("arc_springback") or {}, **{args.kind: block})
    trial = dataclasses.replace(machine, extra=dict(machine.extra, arc_springback=arcs))
    model = getattr(arc_springback, args.kind)(trial, springback(trial))
    data["arc_springback"] = arcs
    return model


def _calibrate_machine(args, material):
    machine = load_machine(args.machine)
    data = profile_data("machines", args.machine)
    if args.kind == "springback":
        columns = calibration.read_columns(args.measurements, ("commanded_deg", "measured_deg"))
        fit = calibration.fit_springback(columns["commanded_deg"], columns["measured_deg"])
        data["springback"] = {"scale": fit.scale, "offset_deg": fit.offset_deg}
        what = "springback calibrated for %s (%d bends, rms %.2f deg)" % (material.name, fit.count, fit.rms_deg)
        text = "springback: command %.4f x angle + %.2f deg (rms %.2f deg over %d bends)" % (
            fit.scale, fit.offset_deg, fit.rms_deg, fit.count)
    else:
        model = _arc_block(args, machine, data)
        what = "%s arcs calibrated for %s" % (args.kind, material.name)
        text = model.describe()
    data["description"] = "%s, %s" % (machine.description or machine.name, what)
    own = "%s-%s" % (machine.name, material.name)
    path = _write("machines", args.name or (machine.name if machine.name.endswith(material.name) else own), data)
    written = load_machine(path)                # what was written loads back and builds its models
    arc_springback.interpolated(written, springback(written))
    arc_springback.strike(written, springback(written))
    print("%s -> %s" % (text, path))


def run(args):
    material = load_material(args.material)
    if hasattr(args, "machine"):
        _calibrate_machine(args, material)
        return
    data = profile_data("materials", args.material)
    if args.kind == "stiffness":
        columns = calibration.read_columns(args.measurements, ("frame", "load_g", "x_mm", "y_mm"),
                                           ("permanent_set_mm",))
        fit = calibration.fit_stiffness(columns, args.set_tolerance)
        data["bending_stiffness_Nm2"] = fit.bending_stiffness_Nm2
        if fit.max_torque_Nm is not None:
            data["max_torque_Nm"] = fit.max_torque_Nm
        text = "k_b %.4g N.m^2 (rms %.3g N.m, %d of %d frames elastic)%s" % (
            fit.bending_stiffness_Nm2, fit.rms_torque_Nm, fit.frames_used, fit.frames,
            "" if fit.max_torque_Nm is None else ", plastic limit %.3g N.m" % fit.max_torque_Nm)
    else:
        columns = calibration.read_columns(args.measurements, ("angle_deg",))
        mu, spread = calibration.fit_friction(columns["angle_deg"])
        data["friction"] = mu
        text = "mu %.3f (spread %.3f over %d tilts)" % (mu, spread, len(columns["angle_deg"]))
    path = _write("materials", args.name or "%s-calibrated" % material.name, data)
    load_material(path)                       # what was written loads back
    print("%s: %s -> %s" % (args.kind, text, path))
