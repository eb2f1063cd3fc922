"""How a TunedWire looks: machine shape grey-blue, target green, tuned points red."""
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
            last = obj.Shape.Solids[-1] if obj.Shape.Solids else None
            if last is not None and type(last.Faces[0].Surface).__name__ == "Sphere":
                colors[-1] = TUNED_COLOR
            if obj.PlaybackPose.startswith("bend"):    # the pin, after the body solids
                from ..tuneit.machine_model import machine_model
                solids = obj.Shape.Solids
                body = len(machine_model(obj.Machine).body)
                first = sum(len(solid.Faces) for solid in solids[:body])
                colors[first:first + len(solids[body].Faces)] = [PIN_COLOR] * len(solids[body].Faces)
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
