"""The springback of a single bend: the profile's line commanded = scale * |angle| + offset_deg.

A single bend (a program's own bend, made on straight wire, Tune-It 3.1) keeps its angle by this
line, read from the profile's ``"springback": {"scale": s, "offset_deg": c}`` (calibrated with
``wirewb calibrate springback``).  The exporters command by it; the machine's limits
(fabricable) and the tuner's simulator use it for what the wire keeps; arcs have their own
models (arc_springback).
"""
import math

from ..errors import WireWBError


def springback(machine):
    """(scale, offset_deg) of the profile, validated: commanded = scale*|a| + offset."""
    data = machine.springback or {}
    scale, offset = data.get("scale", 1.0), data.get("offset_deg", 0.0)
    for key, value in (("scale", scale), ("offset_deg", offset)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise WireWBError("machine profile '%s': springback.%s must be a number" % (machine.name, key))
    if scale <= 0 or offset < 0:
        raise WireWBError("machine profile '%s': springback scale must be positive and offset_deg "
                          "non-negative (they over-bend to compensate)" % machine.name)
    return float(scale), float(offset)


def compensate(angle, machine):
    """The angle to command so that the wire springs back to ``angle``."""
    if angle == 0:
        return 0.0
    scale, offset = springback(machine)
    return math.copysign(abs(angle) * scale + offset, angle)


def uncompensate(commanded, machine):
    """Inverse of ``compensate``: the wire angle a commanded bend leaves."""
    if commanded == 0:
        return 0.0
    scale, offset = springback(machine)
    return math.copysign((abs(commanded) - offset) / scale, commanded)
