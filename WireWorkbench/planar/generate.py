"""Structures with known geometry: plane sections of an ellipsoid, exactly.

A plane cuts the ellipsoid x^2/a^2 + y^2/b^2 + z^2/c^2 = 1 in an ellipse:
scaling by diag(a, b, c) maps the unit sphere's circle in the plane with
normal D n / |D n| at offset n.o / |D n| onto it.  Used by the tests, the
benchmark at the paper's sizes (Table 2) and the demo.
"""
import numpy as np

from ..errors import WireWBError
from ..geometry.crossings import build_structure
from ..geometry.structure import Contour, Plane

# Table 2 of Miguel et al. 2016: (wires, crossings) and the plane families that give them
# here: groups of parallel planes, all pairs from different groups crossing twice.
TABLE2_SIZES = {"Teddy": (4, 10), "Duck": (5, 14), "Airplane": (6, 18), "Car": (6, 22),
                "Chair": (8, 38)}


def ellipse_section(radii, plane, samples):
    """Points (samples, 3) of the plane's section of the ellipsoid, or None when it misses."""
    radii = np.asarray(radii, dtype=float)
    scaled_normal = radii * plane.normal
    offset = float(plane.normal @ plane.origin) / np.linalg.norm(scaled_normal)
    axis = scaled_normal / np.linalg.norm(scaled_normal)
    if abs(offset) >= 1.0:
        return None
    helper = np.eye(3)[np.argmin(np.abs(axis))]
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    angles = np.linspace(0.0, 2.0 * np.pi, samples, endpoint=False)
    circle = offset * axis + np.sqrt(1.0 - offset ** 2) * (np.outer(np.cos(angles), u) +
                                                          np.outer(np.sin(angles), v))
    return circle * radii


def ellipsoid_structure(radii, planes, samples=96):
    """Contours 1..P of the planes' sections and their crossings (mm)."""
    contours = []
    for plane in planes:
        points = ellipse_section(radii, plane, samples)
        if points is None:
            raise WireWBError("plane through %s misses the ellipsoid" % plane.origin.tolist())
        contours.append(Contour(len(contours) + 1, plane, points, True))
    # two polygons meet the planes' line within their chords' sagitta of each other
    sagitta = float(np.max(radii)) * (2.0 * np.pi / samples) ** 2
    return build_structure(contours, tolerance=sagitta)


def plane_families(groups, radii, tilt=0.15):
    """Planes in parallel groups: group k's normal leans from axis k by `tilt` (rad),
    offsets spread inside the ellipsoid so that planes of different groups cross in it."""
    axes = np.eye(3)
    planes = []
    for k, count in enumerate(groups):
        axis = axes[k % 3]
        lean = axes[(k + 1) % 3]
        normal = np.cos(tilt * (k + 1)) * axis + np.sin(tilt * (k + 1)) * lean
        normal /= np.linalg.norm(normal)
        reach = float(np.min(radii))
        for offset in np.linspace(-0.45, 0.45, count) if count > 1 else [0.1 * (k + 1)]:
            planes.append(Plane(normal * offset * reach, normal))
    return planes


def table2_structure(wires, crossings, radii=(120.0, 90.0, 150.0), samples=96):
    """A structure with the given numbers of wires and crossings, as in Table 2.

    Groups of parallel planes never cross each other; planes of different
    groups cross twice, unless two of them meet outside the ellipsoid: the
    group sizes are found by a small exhaustive search, trying each candidate
    until the sections give the count.
    """
    for groups in _groups_for(wires, crossings):
        structure = ellipsoid_structure(radii, plane_families(groups, radii), samples)
        if len(structure.crossings) == crossings:
            return structure
    raise WireWBError("no family of parallel plane groups gives %d wires and %d crossings"
                      % (wires, crossings))


def table2_at_length(wires, crossings, longest_mm, samples=96):
    """table2_structure scaled so that its longest wire is ``longest_mm`` long (a Table 2 row at
    the paper's l_max)."""
    base = table2_structure(wires, crossings, samples=samples)
    longest = max(np.linalg.norm(np.roll(c.points, -1, axis=0) - c.points, axis=1).sum() for c in base.contours)
    factor = longest_mm / longest
    return table2_structure(wires, crossings, radii=tuple(factor * r for r in (120.0, 90.0, 150.0)),
                            samples=samples)


def _groups_for(wires, crossings, max_groups=5):
    """Group sizes whose planes would give `crossings` if every pair of groups met twice."""
    def partitions(total, largest, parts):
        if total == 0:
            yield ()
            return
        if parts == 0:
            return
        for first in range(min(total, largest), 0, -1):
            for rest in partitions(total - first, first, parts - 1):
                yield (first,) + rest

    for groups in partitions(wires, wires, max_groups):
        crossing_pairs = (wires * wires - sum(g * g for g in groups)) // 2
        if 2 * crossing_pairs == crossings:
            yield groups


# directions and offsets (fractions of the box) of up to 12 planes in general position
GENERAL_NORMALS = [(0, 0, 1), (1, 0, 0), (0, 1, 0), (1, 0.7, 0.4), (0.3, 1, 0.2), (1, -0.5, 0.3),
                   (0.2, 0.3, 1), (-0.6, 1, 0.5), (1, 1, 0), (0, 1, -1), (1, 0, -1), (1, -1, 1)]
GENERAL_SHIFTS = [0, 0, 0, 0.05, -0.05, 0.1, 0.15, -0.1, 0.02, -0.08, 0.12, -0.03]


def general_planes(low, high, count):
    """`count` (up to 12) planes near the middle of the box low..high, through no symmetry
    plane of it (a mesh's vertices often lie on those)."""
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    centre = low + (high - low) * np.array([0.5123, 0.4871, 0.5037])
    return [Plane(centre + shift * (high - low), normal)
            for normal, shift in zip(GENERAL_NORMALS[:count], GENERAL_SHIFTS[:count])]
