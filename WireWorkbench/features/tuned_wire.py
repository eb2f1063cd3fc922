"""TunedWire: a fitted wire planned for machine bending (Tune-It section 5).

Parametric on a FittedWire (its bend program), the machine, the beam width,
omega and the seed.  It keeps the machine's bend program (tuned angles,
``tuned`` filled in) and the report of ``wirewb tune`` as JSON, the tuned
points as text, and shows the machine shape beside the target shape with the
tuned points as red balls.  ``plan(obj, progress)`` runs the search with a
progress callback (the task panel's bar and Stop); a recompute with the same
inputs reuses that result instead of searching again.
"""
import hashlib
import json

import FreeCAD as App
import numpy as np

from ..errors import WireWBError
from ..fabrication.bend_program import from_json
from ..profiles import list_profiles
from .base import BaseProxy, add_property, progress_or_panel


def simulated_machines():
    """Profiles that carry a body model (the ones a plan can use)."""
    from ..profiles import load_machine
    names = []
    for name in list_profiles("machines"):
        try:
            if "simulation" in load_machine(name).extra:
                names.append(name)
        except WireWBError:
            continue
    return names


OVERSHOOT_POSE = "bend at step"   # how PlaybackPose begins when it shows the pin's furthest pose


def shows_overshoot(obj):
    """True when the TunedWire's playback frame shows a bend's overshoot pose (the pin in it)."""
    return obj.PlaybackPose.startswith(OVERSHOOT_POSE)


class TunedWire(BaseProxy):
    TYPE = "WireWB::TunedWire"

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyLink", "Base", "Plan", "The fitted wire to plan")
        add_property(obj, "App::PropertyEnumeration", "Machine", "Plan", "Machine with a body model")
        add_property(obj, "App::PropertyInteger", "BeamWidth", "Plan", "Beam width (5 in the paper)", 5)
        add_property(obj, "App::PropertyFloat", "Omega", "Plan",
                     "Probability of tuning a collision-free point (0.3 in the paper)", 0.3)
        add_property(obj, "App::PropertyInteger", "Seed", "Plan", "Seed of the random choices", 0)
        add_property(obj, "App::PropertyBool", "CollisionFree", "Result", "", False, read_only=True)
        add_property(obj, "App::PropertyInteger", "TunedCount", "Result", "", 0, read_only=True)
        add_property(obj, "App::PropertyStringList", "TunedPoints", "Result",
                     "bend, distance from the start, machine and target angles", [], read_only=True)
        add_property(obj, "App::PropertyString", "BendProgram", "Output",
                     "The machine's bend program (JSON): tuned angles, tuned list", "", read_only=True)
        add_property(obj, "App::PropertyString", "Report", "Output",
                     "The report of wirewb tune (JSON)", "", read_only=True)
        add_property(obj, "App::PropertyString", "InputKey", "Output", "", "", hidden=True)
        add_property(obj, "App::PropertyLinkList", "BendPoints", "Bends",
                     "One BendPoint per bend; edit their MachineAngle to change the tuning")
        add_property(obj, "App::PropertyInteger", "PlaybackStep", "Playback",
                     "0: the tuned wire beside its target; k: the machine and the made wire "
                     "before program step k (machine frame)", 0)
        add_property(obj, "App::PropertyEnumeration", "PlaybackProgram", "Playback",
                     "Play the machine's (tuned) program or the design as drawn")
        add_property(obj, "App::PropertyInteger", "PlaybackSteps", "Playback", "", 0,
                     read_only=True)
        add_property(obj, "App::PropertyString", "PlaybackCollision", "Playback",
                     "The first collision of the program played, if any", "", read_only=True)
        add_property(obj, "App::PropertyBool", "PlaybackOvershoot", "Playback",
                     "Just after a bend, show the made wire and the pin where the pin takes them "
                     "furthest (its springback overshoot), not the pose the wire springs back to", True)
        add_property(obj, "App::PropertyString", "PlaybackPose", "Playback",
                     "What the playback frame shows", "", read_only=True)
        if not obj.PlaybackProgram:
            obj.PlaybackProgram = ["machine", "design"]
            obj.PlaybackProgram = "machine"
        if not obj.Machine:
            machines = simulated_machines()
            obj.Machine = machines
            obj.Machine = "tuneit-desktop" if "tuneit-desktop" in machines else machines[0]

    def input_key(self, obj):
        if obj.Base is None or not getattr(obj.Base, "BendProgram", ""):
            raise WireWBError("%s has no fitted wire to plan: select one made by 'Fit for "
                              "bending'" % obj.Label)
        text = json.dumps([obj.Base.BendProgram, obj.Machine, obj.BeamWidth, obj.Omega, obj.Seed])
        return hashlib.sha1(text.encode()).hexdigest()

    def plan(self, obj, progress=None):
        """Run the search and store its results (WireWBError when nothing frees the wire)."""
        from ..tuneit.plan import plan_machine_bending
        from ..tuneit.tuning import Untunable
        key = self.input_key(obj)
        program = from_json(json.loads(obj.Base.BendProgram), source=obj.Base.Label)
        try:
            plan = plan_machine_bending(program, obj.Machine, max(1, obj.BeamWidth),
                                        min(max(obj.Omega, 0.0), 1.0), obj.Seed,
                                        progress=progress)
        except Untunable as exc:
            raise WireWBError(str(exc)) from None
        obj.BendProgram = json.dumps(plan.program.to_json())
        obj.Report = json.dumps(plan.to_json())
        obj.InputKey = key
        self.show(obj, plan.program, from_json(json.loads(obj.Base.BendProgram)), plan.to_json())

    def show(self, obj, made, target, report):
        from ..cad.tuned import tuned_wire_shape
        from ..tuneit.simulation import Simulator
        obj.PlaybackSteps = len(made.steps)
        if obj.PlaybackStep > 0:
            self.show_playback(obj, made if obj.PlaybackProgram == "machine" else target)
            return
        lines = []
        for program in (made, target):
            sim = Simulator(program, obj.Machine)
            config = sim.configuration(sim.angles())
            lines.append(sim.layout.polyline(config.positions, config.frames))
        s = np.concatenate([sim.layout.chord_s0, sim.layout.chord_s1[-1:]])
        points = report["tuned_points"]
        obj.Shape, _ = tuned_wire_shape(lines[0], lines[1], [p["s"] for p in points], s)
        obj.CollisionFree = bool(report["collision_free"])
        obj.TunedCount = len(points)
        obj.TunedPoints = ["bend %d at %.1f mm: machine %.1f deg, bend by hand to %.1f deg"
                           % (p["bend"], p["s"], p["machine_angle"], p["target_angle"])
                           for p in points]

    def show_playback(self, obj, program):
        """The machine and the made part just before step PlaybackStep; the first
        collision of the program marked when it happens in the steps played so far.  Just
        after a bend (with PlaybackOvershoot), the pose at the pin's furthest position
        instead: the made part turned round the outlet by Simulator.pin_turn, the pin with it."""
        from ..cad.tuned import machine_scene
        from ..tuneit.simulation import Simulator, overshoot_pose, to_machine
        sim = Simulator(program, obj.Machine)
        config = sim.configuration(sim.angles())
        step = min(obj.PlaybackStep, len(program.steps))
        positions, frames = config.positions, config.frames
        line = sim.layout.polyline(positions, frames)
        s = np.concatenate([sim.layout.chord_s0, sim.layout.chord_s1[-1:]])
        bend = step - 1
        overshoot = obj.PlaybackOvershoot and bend >= 0 and program.steps[bend].op == "bend" \
            and program.steps[bend].angle
        at = bend if overshoot else step      # the frame of the pose shown
        made = to_machine(line[s <= sim.layout.step_start_s[at] + 1e-9], positions[at], frames[at])
        found = sim.run()
        obj.PlaybackCollision = found.describe(program) if found is not None else ""
        hit = found is not None and found.step < step
        if hit:
            made = np.vstack([made, to_machine(line[int(np.argmin(np.abs(s - found.s)))][None],
                                               positions[at], frames[at])])
        pin = None
        obj.PlaybackPose = "before step %d" % step
        if overshoot:
            angle = program.steps[bend].angle
            made, pin = overshoot_pose(sim, made, angle)
            obj.PlaybackPose = ("%s %d: the pin at its furthest, %.1f deg (the wire keeps %.1f)"
                                % (OVERSHOOT_POSE, bend, abs(sim.pin_turn(angle)), abs(angle)))
        made, hit = (made[:-1], made[-1]) if hit else (made, None)
        obj.Shape = machine_scene(sim.model, made, hit, pin)

    def execute(self, obj):
        if obj.InputKey and obj.InputKey == self.input_key(obj) and obj.BendProgram:
            made = from_json(json.loads(obj.BendProgram))
            target = from_json(json.loads(obj.Base.BendProgram))
            report = json.loads(obj.Report)
            if self.edited(obj, made):
                report = self.apply_edits(obj, made, target, report)
            self.show(obj, made, target, report)
            return
        self.plan(obj)
        self.update_points(obj)

    @staticmethod
    def edited(obj, made):
        return any(abs(float(p.MachineAngle) - made.steps[p.Step].angle) > 1e-9
                   for p in obj.BendPoints if p.Step < len(made.steps))

    def apply_edits(self, obj, made, target, report):
        """The bend points' angles into the machine's program; tuned list and collision
        check redone (no search)."""
        from ..fabrication.bend_program import Tuned
        from ..tuneit.simulation import Simulator
        for point in obj.BendPoints:
            made.steps[point.Step].angle = float(point.MachineAngle)
        made.tuned = [Tuned(p.Step, float(p.MachineAngle), target.steps[p.Step].angle)
                      for p in obj.BendPoints
                      if abs(float(p.MachineAngle) - target.steps[p.Step].angle) > 1e-9]
        found = Simulator(made, obj.Machine).run()
        report.update(collision_free=found is None, edited_by_hand=True,
                      collision=found.describe(made) if found is not None else None,
                      tuned_points=[{"bend": p.Bend, "step": p.Step, "s": float(p.Distance),
                                     "machine_angle": float(p.MachineAngle),
                                     "target_angle": float(p.TargetAngle)}
                                    for p in obj.BendPoints
                                    if abs(float(p.MachineAngle) - float(p.TargetAngle)) > 1e-9])
        obj.BendProgram = json.dumps(made.to_json())
        obj.Report = json.dumps(report)
        return report

    def update_points(self, obj):
        """The bend points take the planned angles (after a new search)."""
        made = from_json(json.loads(obj.BendProgram))
        for point in obj.BendPoints:
            point.MachineAngle = made.steps[point.Step].angle


def add_bend_points(obj):
    """One BendPoint per bend of a planned TunedWire, on its target shape."""
    from ..tuneit.simulation import Simulator
    from .bend_point import make_bend_point
    made = from_json(json.loads(obj.BendProgram))
    target = from_json(json.loads(obj.Base.BendProgram))
    sim = Simulator(target, obj.Machine)
    config = sim.configuration(sim.angles())
    points = []
    for bend, step in enumerate(sim.layout.bend_steps):
        points.append(make_bend_point(obj.Document, bend + 1, step,
                                      float(sim.layout.step_start_s[step]),
                                      target.steps[step].angle, made.steps[step].angle,
                                      config.positions[step]))
    obj.BendPoints = points
    return points


def make_tuned_wire(fitted, machine=None, beam=None, omega=None, seed=None, progress=None):
    """A TunedWire on a FittedWire, planned now (with progress) and shown."""
    obj = fitted.Document.addObject("Part::FeaturePython", "TunedWire")
    TunedWire(obj)
    obj.Base = fitted
    for prop, value in (("Machine", machine), ("BeamWidth", beam), ("Omega", omega), ("Seed", seed)):
        if value is not None:
            setattr(obj, prop, value)
    obj.Label = "Tuned " + fitted.Label
    obj.Proxy.plan(obj, progress_or_panel(progress))
    add_bend_points(obj)
    if App.GuiUp:
        from ..gui.tune_view import ViewProviderTunedWire
        ViewProviderTunedWire(obj.ViewObject)
    return obj
