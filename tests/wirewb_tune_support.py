"""Programs with known answers and an independent replay checker for the tuning tests.

``brute_force_collisions`` is a second computation of the simulator's verdict
that shares none of its code: it replays the program with
fabrication.bend_program.replay, moves every point of the made wire through
each motion in small fixed steps (no adaptive bound), and measures distances
point by point.
"""
import math

import numpy as np

from WireWorkbench.fabrication.bend_program import BendProgram, Step, replay
from WireWorkbench.geometry.vectors import rotation_matrix


def program_of(*ops, diameter=1.5):
    """A BendProgram from ("feed", L), ("bend", a), ("arc", L, a), ("rotate", a) tuples."""
    steps = []
    for op in ops:
        if op[0] == "feed":
            steps.append(Step("feed", length=op[1]))
        elif op[0] in ("bend", "rotate"):
            steps.append(Step(op[0], angle=op[1]))
        else:
            steps.append(Step("arc", length=op[1], angle=op[2],
                              method=op[3] if len(op) > 3 else "interpolated"))
    steps.append(Step("cut"))
    return BendProgram(steps=steps, diameter=diameter, machine="tuneit-desktop")


def square_spiral(turns, first=200.0, step=-15.0, angle=90.0):
    """An inward square spiral made from its outer end: the made turns enclose the outlet."""
    ops, length = [], first
    for _ in range(turns):
        ops += [("feed", length), ("bend", angle)]
        length += step
    ops.append(("feed", length))
    return program_of(*ops)


def zigzag(bends, length=40.0, angle=35.0):
    """Alternating gentle bends: nothing comes near the machine or itself."""
    ops = []
    for k in range(bends):
        ops += [("feed", length), ("bend", angle if k % 2 == 0 else -angle)]
    ops.append(("feed", length))
    return program_of(*ops)


def trapped_arc():
    """Fig. 16-like: after bend 1 an interpolated arc of 330 deg, radius 30 mm, whose own
    circle passes through the feeder whatever bend 1 is."""
    return program_of(("feed", 30.0), ("bend", 20.0), ("feed", 20.0),
                      ("arc", math.radians(330.0) * 30.0, 330.0), ("feed", 10.0))


def _points_and_frames(program, spacing):
    """Dense points of the wire with, for each, the index of the step that made it; and
    the (position, heading, normal) before every step (from bend_program.replay)."""
    traced = replay(program, arc_step_deg=0.5)
    points, owners = [traced.points[0]], [0]
    for k, vertex in enumerate(traced.vertices):
        previous = traced.vertices[k - 1] if k else 0
        for a, b in zip(traced.points[previous:vertex], traced.points[previous + 1:vertex + 1]):
            count = max(1, int(math.ceil(np.linalg.norm(b - a) / spacing)))
            for t in np.arange(1, count + 1) / count:
                points.append(a + t * (b - a))
                owners.append(k)
    frames = [(np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 0, 1.0]))]
    for k, vertex in enumerate(traced.vertices):
        heading, normal = traced.frames[k]
        frames.append((traced.points[vertex], heading, normal))
    return np.array(points), np.array(owners), frames


def _machine_frame(points, frame):
    position, heading, normal = frame
    left = np.cross(normal, heading)
    rel = points - position
    return np.column_stack([-(rel @ heading), -(rel @ left), rel @ normal])


def brute_force_collisions(program, model, spacing=0.25, turn_step_deg=0.25,
                           slide_step=0.25, window=None, springback=(1.0, 0.0)):
    """Smallest clearance (mm) of the made wire to the machine body during every motion,
    and of the finished wire to itself (non-adjacent points), by plain sampling.  A bend
    a turns the made part to scale |a| + offset (``springback``, the pin's overshoot)."""
    points, owners, frames = _points_and_frames(program, spacing)
    radius = program.diameter / 2.0
    worst_body = math.inf

    def body_gap(p):
        return min(float(np.min(solid.distance(p))) for solid in model.body) - radius

    for k, step in enumerate(program.steps):
        made = _machine_frame(points[owners < k], frames[k])
        if not len(made):
            continue
        if step.op == "bend" and step.angle:
            turn = math.copysign(springback[0] * abs(step.angle) + springback[1], step.angle)
            count = int(math.ceil(abs(turn) / turn_step_deg))
            for t in np.arange(count + 1) / count:
                rot = rotation_matrix(np.array([0, 0, 1.0]), -math.radians(turn) * t)
                worst_body = min(worst_body, body_gap(made @ rot.T))
        elif step.op == "rotate" and step.angle:
            count = int(math.ceil(abs(step.angle) / turn_step_deg))
            for t in np.arange(count + 1) / count:
                rot = rotation_matrix(np.array([1.0, 0, 0]), math.radians(step.angle) * t)
                worst_body = min(worst_body, body_gap(made @ rot.T))
        elif step.op in ("feed", "arc"):
            after = _machine_frame(points[owners <= k], frames[k + 1])
            before = made
            count = int(math.ceil(step.length / slide_step))
            if step.op == "feed":
                for t in np.arange(count + 1) / count:
                    worst_body = min(worst_body, body_gap(before + [step.length * t, 0, 0]))
            else:
                radius_arc = step.length / abs(math.radians(step.angle))
                centre = np.array([0.0, -math.copysign(radius_arc, step.angle), 0.0])
                for t in np.arange(count + 1) / count:
                    rot = rotation_matrix(np.array([0, 0, 1.0]), -math.radians(step.angle) * t)
                    worst_body = min(worst_body, body_gap((before - centre) @ rot.T + centre))
            worst_body = min(worst_body, body_gap(after))
    # the finished wire against itself (it only grows: the end is the worst moment)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    window = 4.0 * program.diameter if window is None else window
    worst_self = math.inf
    for i in range(0, len(points), 2):
        far = np.abs(s - s[i]) >= window
        if far.any():
            worst_self = min(worst_self, float(np.min(np.linalg.norm(points[far] - points[i],
                                                                     axis=1))))
    return worst_body, worst_self - program.diameter
