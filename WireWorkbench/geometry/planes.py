"""Slice planes as users write them: "z=10", "x=-5", "origin=0,0,5 normal=0,0.2,1"."""
import re

import numpy as np

from ..errors import WireWBError
from ..limits import MAX_COORDINATE_MM
from .structure import Plane

AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
SYNTAX = 'write "z=10" (or x=, y=) or "origin=X,Y,Z normal=X,Y,Z"'


def _vector(text, what, plane_text):
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not np.all(np.isfinite(values)):
        raise WireWBError("plane '%s': %s must be three numbers X,Y,Z; %s" % (plane_text, what, SYNTAX))
    _check_bound(max(abs(v) for v in values), what, plane_text)
    return np.array(values)


def _check_bound(value, what, plane_text):
    """Numbers past MAX_COORDINATE_MM overflow the geometry (a normal's length, OCC's planes)."""
    if not value <= MAX_COORDINATE_MM:
        raise WireWBError("plane '%s': %s holds %g, beyond the +-%g (1 km in mm) a plane may use"
                          % (plane_text, what, value, MAX_COORDINATE_MM))


def parse_plane(text):
    stripped = text.strip().lower()
    axis = re.fullmatch(r"([xyz])\s*=\s*([-+0-9.eE]+)", stripped)
    if axis:
        try:
            offset = float(axis.group(2))
        except ValueError:
            raise WireWBError("plane '%s': bad offset; %s" % (text, SYNTAX)) from None
        _check_bound(abs(offset), "the offset", text)
        normal = np.array(AXES[axis.group(1)])
        return Plane(normal * offset, normal)
    fields = dict(re.findall(r"(origin|normal)\s*=\s*(\S+)", stripped))
    if set(fields) != {"origin", "normal"}:
        raise WireWBError("cannot read plane '%s'; %s" % (text, SYNTAX))
    normal = _vector(fields["normal"], "normal", text)
    if np.linalg.norm(normal) < 1e-12:
        raise WireWBError("plane '%s': the normal must not be zero" % text)
    return Plane(_vector(fields["origin"], "origin", text), normal)


def check_distinct(planes, tolerance):
    """Raise when two planes coincide: they would give the same contours twice."""
    for i, a in enumerate(planes):
        for j in range(i + 1, len(planes)):
            b = planes[j]
            parallel = abs(abs(float(np.dot(a.normal, b.normal))) - 1.0) < 1e-9
            if parallel and abs(float(a.signed_distance(b.origin))) <= tolerance:
                raise WireWBError("planes %d and %d coincide; remove one of them" % (i + 1, j + 1))
