"""Plane sections of triangle meshes (Miguel et al. 2016, section 3: the user
places planes and the contours are their intersection with the surface).

Only triangles that straddle a plane reach its contour, so the work here
follows the contour, not the mesh: one vectorized pass finds the mesh edges
that cross the plane, an intersection routine (OCC's in the cad layer, linear
interpolation here) gives one point per crossed edge, and the triangles join
those points into loops.  Mesh vertices lying on the plane are nodes of their
own, so a contour through a vertex is not doubled.
"""
from dataclasses import dataclass

import numpy as np

from ..errors import WireWBError
from .mesh_files import without_repeated_triangles
from .vectors import diagonal, format_vector


@dataclass
class Loop:
    points: np.ndarray   # (n, 3), first point not repeated
    closed: bool


def interpolate_edges(points, edges, distances):
    """Points where mesh edges (k, 2) cross the plane, by linear interpolation."""
    da, db = distances[edges[:, 0]], distances[edges[:, 1]]
    t = (da / (da - db))[:, None]
    return points[edges[:, 0]] + t * (points[edges[:, 1]] - points[edges[:, 0]])


def section_segments(distances, triangles):
    """Segments of the section, as pairs of node ids, vectorized over the triangles.

    A node is a mesh vertex on the plane (key v) or a mesh edge a < b that
    crosses it strictly (key N + a N + b, N the vertex count).  Returns (node
    keys, segments (m, 2) indexing those keys).  A triangle gives a segment
    when exactly two of its corners and edges reach the plane; one means it
    only touches a corner, three that it lies in the plane, where its
    neighbours give the contour.
    """
    count = len(distances)
    sign = np.sign(distances).astype(np.int8)
    corner_signs = sign[triangles]
    same_side = (corner_signs == corner_signs[:, :1]).all(axis=1) & (corner_signs[:, 0] != 0)
    tris, corner_signs = triangles[~same_side], corner_signs[~same_side]
    following = np.roll(tris, -1, axis=1)
    crossing = corner_signs * np.roll(corner_signs, -1, axis=1) < 0
    edge_keys = count + np.minimum(tris, following) * count + np.maximum(tris, following)
    ends = np.concatenate([np.where(corner_signs == 0, tris, -1), np.where(crossing, edge_keys, -1)], axis=1)
    ends = -np.sort(-ends, axis=1)          # the ends of each triangle first, -1 padding after
    two = (ends[:, 1] >= 0) & (ends[:, 2] < 0) & (ends[:, 0] != ends[:, 1])
    pairs = np.unique(np.sort(ends[two, :2], axis=1), axis=0)
    keys, segments = np.unique(pairs, return_inverse=True)
    return keys, segments.reshape(-1, 2)


def chain_segments(segment_count_nodes, segments):
    """Join segments into polylines; returns a list of (node ids, closed).

    Nodes of degree 2 continue a chain; degree 1 ends an open chain (a hole in
    the mesh); a node shared by more than two segments (a non-manifold edge)
    ends every chain through it.
    """
    neighbours = [[] for _ in range(segment_count_nodes)]
    for a, b in segments:
        neighbours[a].append(b)
        neighbours[b].append(a)
    used = set()
    chains = []

    def walk(start, nxt):
        chain = [start]
        previous, current = start, nxt
        while True:
            used.add((min(previous, current), max(previous, current)))
            if current == start:
                return chain, True
            chain.append(current)
            if len(neighbours[current]) != 2:
                return chain, False
            a, b = neighbours[current]
            following = b if a == previous else a
            if (min(current, following), max(current, following)) in used:
                return chain, False
            previous, current = current, following

    # open chains first, from their ends, so a loop walk never starts mid-chain
    ends = [n for n in range(segment_count_nodes) if len(neighbours[n]) not in (0, 2)]
    for start in ends + list(range(segment_count_nodes)):
        for nxt in neighbours[start]:
            if (min(start, nxt), max(start, nxt)) not in used:
                chains.append(walk(start, nxt))
    return chains


def mesh_edges_report(triangles):
    """(boundary edge count, non-manifold edge count) by index topology.

    Each undirected edge a < b is one int64 key a N + b (N above every index),
    so the counts come from one 1-D sort instead of a row-wise unique.
    """
    triangles = np.asarray(triangles, dtype=np.int64)
    if not len(triangles):
        return 0, 0
    starts = triangles.ravel()
    ends = triangles[:, [1, 2, 0]].ravel()
    keys = np.minimum(starts, ends) * (int(triangles.max()) + 1) + np.maximum(starts, ends)
    keys.sort()
    boundaries = np.flatnonzero(np.diff(keys)) + 1
    counts = np.diff(np.concatenate([[0], boundaries, [len(keys)]]))
    return int(np.sum(counts == 1)), int(np.sum(counts > 2))


class MeshSource:
    """A triangle mesh as a geometry.sectioning.ShapeSource.

    intersector(plane) -> intersect(points, edges, distances) gives the
    crossing points of mesh edges (cad.slicing: OCC's exact ones); None:
    linear interpolation.  Mesh contours meet at the same triangle points, so
    the crossing tolerance is float rounding only.
    """

    def __init__(self, points, triangles, intersector=None):
        self.points = np.asarray(points, dtype=float)
        # two copies of one shell (their vertices merged) would give every contour twice
        self.triangles, self.repeated = without_repeated_triangles(np.asarray(triangles, dtype=np.int64))
        self.intersector = intersector
        self.size = diagonal(self.points)
        self.crossing_tolerance = 1e-6 * self.size

    def section(self, plane):
        intersect = self.intersector(plane) if self.intersector is not None else None
        return section_mesh(self.points, self.triangles, plane, intersect=intersect, scale=self.size)

    def notes(self):
        boundary, non_manifold = mesh_edges_report(self.triangles)
        notes = []
        if self.repeated:
            notes.append("%d triangles repeat others: the mesh has overlapping shells; each is sliced once"
                         % self.repeated)
        if boundary:
            notes.append("the mesh is open (%d boundary edges): its contours may be open wires, "
                         "which are still valid" % boundary)
        if non_manifold:
            notes.append("the mesh has %d non-manifold edges: contours end where they meet one"
                         % non_manifold)
        return notes


def section_mesh(points, triangles, plane, intersect=None, scale=None):
    """Loops where a plane cuts a triangle mesh.

    points (N, 3) and triangles (T, 3) describe the mesh; plane is a
    geometry.structure.Plane.  intersect(points, edges, distances) -> (k, 3)
    computes the crossing points of the given mesh edges (default: linear
    interpolation).  Raises WireWBError when the plane misses the mesh.
    """
    points = np.asarray(points, dtype=float)
    triangles = np.asarray(triangles, dtype=np.int64)
    # vertices within rounding of the plane are on it, so they become vertex nodes
    distances = plane.signed_distance(points, snap_size=diagonal(points) if scale is None else scale)
    if distances.min() > 0 or distances.max() < 0:
        raise WireWBError("the plane through %s with normal %s misses the shape "
                          "(signed distances from %.4g to %.4g mm)"
                          % (format_vector(plane.origin), format_vector(plane.normal), distances.min(), distances.max()))
    keys, segments = section_segments(distances, triangles)
    count = len(points)
    node_points = np.empty((len(keys), 3))
    on_edge = keys >= count
    if on_edge.any():
        edge_keys = keys[on_edge] - count
        edges = np.stack([edge_keys // count, edge_keys % count], axis=1)
        node_points[on_edge] = (intersect or interpolate_edges)(points, edges, distances)
    node_points[~on_edge] = points[keys[~on_edge]]
    loops = []
    for chain, closed in chain_segments(len(keys), segments):
        loops.append(Loop(node_points[chain], closed))
    return loops

