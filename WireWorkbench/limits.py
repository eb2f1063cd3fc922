"""What a real machine, wire and drawing can be: inputs beyond these are refused, not attempted.

The bounds are far past any sculpture (a kilometre of wire, a million points),
so they never stop real work; they stop a malformed or hostile file from
taking minutes and gigabytes before failing.
"""
import math

import numpy as np

from .errors import WireWBError

MAX_COORDINATE_MM = 1e6        # 1 km from the origin: no bender or sculpture is larger
MAX_WIRE_LENGTH_MM = 1e6       # 1 km of wire, more than a whole coil of 3 mm steel
MAX_TURN_DEG = 360.0 * 1000    # an arc winds at most a thousand times (a long spring)
MAX_POINTS = 1_000_000         # points of one file (samples, vertices)
MAX_STEPS = 1_000_000          # steps of one bend program
MAX_SVG_ELEMENTS = 100_000     # SVG elements once every <use> is expanded
MAX_NESTING = 200              # depth of SVG groups (real drawings nest a few levels)
MAX_TEXT_BYTES = 256 << 20     # a text input read whole (a million-point CSV is about 30 MB)


def check_coordinates(points, where):
    """Refuse points that are not finite or lie beyond MAX_COORDINATE_MM."""
    points = np.asarray(points, dtype=float)
    if points.size and not np.all(np.isfinite(points)):
        raise WireWBError("%s: a coordinate is not a finite number (NaN or infinity)" % where)
    if points.size and np.abs(points).max() > MAX_COORDINATE_MM:
        raise WireWBError("%s: a coordinate of %.3g mm lies beyond %g mm (1 km) from the origin; "
                          "check the file's units or scale it down" % (where, np.abs(points).max(),
                                                                       MAX_COORDINATE_MM))
    return points


def check_count(count, limit, what, where):
    if count > limit:
        raise WireWBError("%s: %d %s exceed the limit of %d" % (where, count, what, limit))


def check_length(length_mm, where):
    """Refuse a wire longer than MAX_WIRE_LENGTH_MM (or not a finite length)."""
    if not math.isfinite(length_mm) or length_mm > MAX_WIRE_LENGTH_MM:
        raise WireWBError("%s: %.3g mm of wire is more than the %g mm (1 km) any machine feeds"
                          % (where, length_mm, MAX_WIRE_LENGTH_MM))
