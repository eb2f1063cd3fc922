"""The slicing pipeline (Miguel et al. 2016, section 3): planes in, contours and crossings out.

A shape to slice is a ShapeSource: it knows its size, how far apart two
contours' points on their planes' common line may be and still cross, and
the loops of one plane's section.  The cad layer implements it for meshes
(exact OCC edge intersections) and B-rep solids; geometry.slicing.MeshSource
is the pure mesh version.  Everything else is here, in plain data: checking
the planes, cleaning the loops, the warnings, the structure with its
crossings (geometry.crossings) and resampling.  A source is built once, so a
mesh is converted to arrays once per CLI run or document recompute.
"""
from dataclasses import dataclass, field
from typing import Protocol

from ..errors import WireWBError
from . import polyline
from .crossings import build_structure, resample_structure
from .mesh_files import coincident_loops
from .planes import check_distinct
from .structure import Contour, Structure
from .vectors import format_vector

MIN_LOOP_POINTS = 3
MIN_LOOP_FRACTION = 0.01    # default shortest loop kept, as a fraction of the shape's size


class ShapeSource(Protocol):
    size: float                 # mm, the diagonal of the bounding box
    crossing_tolerance: float   # mm

    def section(self, plane):
        """Loops (geometry.slicing.Loop) where the plane cuts the shape; WireWBError when it misses."""

    def notes(self):
        """Warnings about the shape itself (an open or non-manifold mesh), as text lines."""


@dataclass
class SliceResult:
    structure: Structure
    warnings: list = field(default_factory=list)
    plane_of_contour: dict = field(default_factory=dict)   # contour id -> index of its plane


def clean_loops(loops, size, min_loop_length=0.0, warnings=None):
    """The loops without repeated points, those with three points or more and at least
    min_loop_length long, longest first (a stable order for contour ids)."""
    kept = []
    for loop in loops:
        points = polyline.clean(loop.points, loop.closed, 1e-9 * size)
        closed = loop.closed and len(points) >= MIN_LOOP_POINTS
        loop_length = polyline.length(points, closed) if len(points) > 1 else 0.0
        if len(points) < MIN_LOOP_POINTS or loop_length < min_loop_length:
            if warnings is not None:
                why = ("fewer than %d distinct points" % MIN_LOOP_POINTS if len(points) < MIN_LOOP_POINTS
                       else "shorter than %.3g mm" % min_loop_length)
                warnings.append("dropped a degenerate loop of %d points and %.3g mm (%s)"
                                % (len(points), loop_length, why))
            continue
        kept.append((loop_length, type(loop)(points, closed)))
    kept.sort(key=lambda item: -item[0])
    return [loop for _, loop in kept]


def slice_source(source, planes, spacing=None, tolerance=None, min_loop_length=None, plane_names=None):
    """Slice a ShapeSource with planes: a SliceResult whose contours are numbered from 1
    in plane order, longest loop first within a plane.

    Open loops (from open meshes) are kept and reported; loops shorter than
    min_loop_length (default 1 % of the shape's size) or with fewer than three
    points are dropped and reported.  plane_names: what messages call the planes
    (default "plane 1", "plane 2", ...).
    """
    if not planes:
        raise WireWBError("no slice planes given; add at least one plane")
    size = source.size
    tolerance = tolerance if tolerance is not None else source.crossing_tolerance
    min_loop_length = min_loop_length if min_loop_length is not None else MIN_LOOP_FRACTION * size
    check_distinct(planes, tolerance)
    names = plane_names or ["plane %d" % (index + 1) for index in range(len(planes))]
    warnings = list(source.notes())
    contours, plane_of = [], {}
    for index, plane in enumerate(planes):
        try:
            loops = clean_loops(source.section(plane), size, min_loop_length, warnings)
        except WireWBError as exc:
            raise WireWBError("%s: %s" % (names[index], exc)) from None
        for i, j in coincident_loops(loops, tolerance):
            warnings.append("contours %d and %d of %s coincide: the shape has overlapping shells there; "
                            "remove one" % (len(contours) + i + 1, len(contours) + j + 1, names[index]))
        for loop in loops:
            contours.append(Contour(len(contours) + 1, plane, loop.points, loop.closed))
            plane_of[len(contours)] = index
            if not loop.closed:
                warnings.append("%s: contour %d is open (the mesh has a hole there)"
                                % (names[index], len(contours)))
    if not contours:
        raise WireWBError("the planes give no usable contour: every loop was degenerate; "
                          "move the planes into the thick of the shape")
    structure = build_structure(contours, tolerance)
    for touch in structure.touches:
        warnings.append("contours %d and %d touch without crossing near %s (gap %.3g mm)"
                        % (touch["contours"][0], touch["contours"][1], format_vector(touch["point"]),
                           touch["gap"]))
    if spacing:
        structure = resample_structure(structure, spacing)
    return SliceResult(structure, warnings, plane_of)
