"""wirewb calibrate: machine and material profiles from measurements (Miguel 5.1, 5.2).

springback: a machine profile for one machine and wire, named MACHINE-MATERIAL;
stiffness and friction: a material profile, named MATERIAL-calibrated.  Both go
to the user's profile folder (WIREWB_PROFILES or ~/.wirewb/profiles), where they
shadow nothing built in and are found by name by every command.
"""
import os

from ..fabrication import calibration
from ..fileio import write_json
from ..profiles import load_machine, load_material, profile_data, user_folder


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


def run(args):
    material = load_material(args.material)
    if args.kind == "springback":
        columns = calibration.read_columns(args.measurements, ("commanded_deg", "measured_deg"))
        fit = calibration.fit_springback(columns["commanded_deg"], columns["measured_deg"])
        machine = load_machine(args.machine)
        data = profile_data("machines", args.machine)
        data["springback"] = {"scale": fit.scale, "offset_deg": fit.offset_deg}
        data["description"] = "%s, springback calibrated for %s (%d bends, rms %.2f deg)" % (
            machine.description or machine.name, material.name, fit.count, fit.rms_deg)
        path = _write("machines", args.name or "%s-%s" % (machine.name, material.name), data)
        print("springback: command %.4f x angle + %.2f deg (rms %.2f deg over %d bends) -> %s"
              % (fit.scale, fit.offset_deg, fit.rms_deg, fit.count, path))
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
