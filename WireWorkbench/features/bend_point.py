"""BendPoint: one bend of a tuned wire as a document object (the design card's bend points).

Each bend of a TunedWire is selectable in the tree and the 3D view (a small
ball on the target shape), with its distance along the wire, its target
angle, the angle the machine makes and whether it is tuned.  Editing
MachineAngle by hand recomputes the TunedWire: its machine shape, its bend
program and the collision check (TunedWire.execute reads the points).
"""
import FreeCAD as App

from .base import BaseProxy, add_property

BALL_MM = 1.5


class BendPoint(BaseProxy):
    TYPE = "WireWB::BendPoint"

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyInteger", "Bend", "Bend", "Bend number along the wire", 0,
                     read_only=True)
        add_property(obj, "App::PropertyInteger", "Step", "Bend", "Index of its bend step", 0,
                     read_only=True)
        add_property(obj, "App::PropertyLength", "Distance", "Bend",
                     "Distance along the wire from its start", 0.0, read_only=True)
        add_property(obj, "App::PropertyAngle", "TargetAngle", "Bend", "The design's angle", 0.0,
                     read_only=True)
        add_property(obj, "App::PropertyAngle", "MachineAngle", "Bend",
                     "The angle the machine bends (edit it to tune or untune this bend)", 0.0)
        add_property(obj, "App::PropertyBool", "Tuned", "Bend",
                     "Made at another angle by the machine, bent to the target by hand", False,
                     read_only=True)
        add_property(obj, "App::PropertyVector", "Position", "Bend", "", App.Vector(),
                     hidden=True)

    def execute(self, obj):
        import Part
        obj.Tuned = abs(float(obj.MachineAngle) - float(obj.TargetAngle)) > 1e-9
        obj.Shape = Part.makeSphere(BALL_MM * (2.0 if obj.Tuned else 1.0), obj.Position)


def make_bend_point(doc, bend, step, distance, target, machine, position):
    obj = doc.addObject("Part::FeaturePython", "BendPoint")
    BendPoint(obj)
    obj.Bend, obj.Step, obj.Distance = bend, step, distance
    obj.TargetAngle, obj.MachineAngle = target, machine
    obj.Tuned = abs(machine - target) > 1e-9
    obj.Position = App.Vector(*position)
    obj.Label = "Bend %d" % bend
    if App.GuiUp:
        obj.ViewObject.ShapeColor = (0.9, 0.1, 0.1) if obj.Tuned else (0.3, 0.3, 0.3)
    return obj
