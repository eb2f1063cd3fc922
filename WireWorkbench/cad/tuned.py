"""The Part shape of a tuned wire: its machine shape beside its target shape, tuned points as balls."""
import numpy as np

from .freecad_env import import_freecad

BALL_MM = 3.0      # radius of the balls marking tuned points
GAP_FACTOR = 0.15  # space between the two shapes, as a fraction of the wire's size


def tuned_wire_shape(machine_line, target_line, tuned_s, s_of_points):
    """Part compound: [machine wire, target wire, one ball per tuned point on each].

    Lines are (n, 3) program-frame centre lines; the machine shape is moved
    beside the target along +x.  ``tuned_s``: arc lengths of tuned points;
    ``s_of_points``: arc length of every point of the lines.  Returns (shape,
    number of wire edges of each line)."""
    import_freecad()
    import FreeCAD as App
    import Part
    width = float(np.ptp(target_line[:, 0]))
    offset = np.array([float(target_line[:, 0].max() - machine_line[:, 0].min()) +
                       GAP_FACTOR * width + 4 * BALL_MM, 0.0, 0.0])
    lines = (machine_line + offset, target_line)
    shapes = [Part.makePolygon([App.Vector(*p) for p in line]) for line in lines]
    balls = [Part.makeSphere(BALL_MM, App.Vector(*line[int(np.argmin(np.abs(s_of_points - s)))]))
             for line in lines for s in tuned_s]
    return Part.Compound(shapes + balls), [len(shapes[0].Edges), len(shapes[1].Edges)]


def machine_scene(model, made_line, hit_point=None, pin=None):
    """Part compound for a playback frame, in the machine frame: the made part as a
    polyline, the body solids, the bending pin when given (a Cylinder, right after the
    body solids), and a ball where a collision happens."""
    import_freecad()
    import FreeCAD as App
    import Part
    from ..tuneit.machine_model import Box
    parts = []
    if len(made_line) > 1:
        parts.append(Part.makePolygon([App.Vector(*p) for p in made_line]))
    for solid in tuple(model.body) + ((pin,) if pin is not None else ()):
        if isinstance(solid, Box):
            size = solid.high - solid.low
            parts.append(Part.makeBox(*size, App.Vector(*solid.low)))
        else:
            axis = solid.end - solid.start
            parts.append(Part.makeCylinder(solid.radius, float(np.linalg.norm(axis)),
                                           App.Vector(*solid.start), App.Vector(*axis)))
    if hit_point is not None:
        parts.append(Part.makeSphere(BALL_MM, App.Vector(*hit_point)))
    return Part.Compound(parts)
