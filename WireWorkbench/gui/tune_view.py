"""How a TunedWire looks: machine shape grey-blue, target green, tuned points red."""
from ..features.tuned_wire import shows_overshoot
from .view_providers import ViewProviderFittedWire

MACHINE_COLOR = (0.35, 0.45, 0.65)
BODY_COLOR = (0.70, 0.70, 0.70)
TARGET_COLOR = (0.20, 0.65, 0.30)
TUNED_COLOR = (0.90, 0.10, 0.10)
PIN_COLOR = (0.95, 0.55, 0.10)


class ViewProviderTunedWire(ViewProviderFittedWire):
    """Recoloured after each new shape, as a fitted wire is (its updateData)."""
    ICON = "WireWB_PlanMachineBending"

    def setup(self, vobj):
        vobj.LineWidth = 4.0
        vobj.PointSize = 1.0
        vobj.ShapeColor = TUNED_COLOR

    def claimChildren(self):
        return list(self.Object.BendPoints)

    @staticmethod
    def color_segments(obj):
        if obj.PlaybackStep > 0:
            # the machine body grey and see-through, a collision point red
            faces = obj.Shape.Faces
            colors = [BODY_COLOR] * len(faces)
            solids = obj.Shape.Solids
            ball = int(bool(solids) and type(solids[-1].Faces[0].Surface).__name__ == "Sphere")
            if ball:
                colors[-1] = TUNED_COLOR
            if shows_overshoot(obj):    # the pin: the last solid before the ball (cad.tuned.machine_scene)
                pin_faces = len(solids[-1 - ball].Faces)
                end = len(faces) - ball
                colors[end - pin_faces:end] = [PIN_COLOR] * pin_faces
            obj.ViewObject.Transparency = 55
            obj.ViewObject.DiffuseColor = colors
            first = obj.Shape.childShapes()[0]
            wire = len(first.Edges) if not first.Solids else 0
            obj.ViewObject.LineColorArray = [MACHINE_COLOR] * wire + \
                [(0.45, 0.45, 0.45)] * (len(obj.Shape.Edges) - wire)
            return
        obj.ViewObject.Transparency = 0
        obj.ViewObject.DiffuseColor = [TUNED_COLOR] * len(obj.Shape.Faces)
        machine, target = obj.Shape.childShapes()[:2]
        colors = [MACHINE_COLOR] * len(machine.Edges) + [TARGET_COLOR] * len(target.Edges)
        colors += [TUNED_COLOR] * (len(obj.Shape.Edges) - len(colors))
        obj.ViewObject.LineColorArray = colors
