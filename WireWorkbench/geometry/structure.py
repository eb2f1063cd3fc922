"""Plain data of a planar-rod structure: contours on planes and their crossings.

Miguel et al. 2016, section 4.1: P planar polylines Gamma^(i), each on a plane
with normal n^(i); a crossing c joins point r of polyline i and point s of
polyline j at x_c.  Produced by slicing (cad layer), consumed by planar/.
"""
from dataclasses import dataclass, field

import numpy as np

from ..errors import WireWBError


@dataclass
class Plane:
    origin: np.ndarray   # (3,) mm
    normal: np.ndarray   # (3,) unit

    def __post_init__(self):
        self.origin = np.asarray(self.origin, dtype=float)
        normal = np.asarray(self.normal, dtype=float)
        self.normal = normal / np.linalg.norm(normal)

    def signed_distance(self, points, snap_size=None):
        """Signed distances; with snap_size (the shape's size, mm), those within rounding
        of the plane are exactly 0, so points that lie on it count as on it."""
        distances = (np.asarray(points, dtype=float) - self.origin) @ self.normal
        if snap_size is None:
            return distances
        return np.where(np.abs(distances) <= 1e-12 * max(snap_size, 1.0), 0.0, distances)

    def is_parallel(self, other):
        return float(np.linalg.norm(np.cross(self.normal, other.normal))) < 1e-9

    def to_json(self):
        return {"origin": self.origin.tolist(), "normal": self.normal.tolist()}


@dataclass
class Contour:
    id: int
    plane: Plane
    points: np.ndarray          # (n, 3); a closed loop does not repeat its first point
    closed: bool = True
    name: str = ""

    def to_json(self):
        return {"id": self.id, "plane": self.plane.to_json(), "closed": bool(self.closed),
                "points": np.asarray(self.points).tolist()}


@dataclass
class Crossing:
    """x_c of two contours.  Its id, "a-b.k", names the pair and k, its rank (from 1)
    along the planes' common line n_a x n_b: the same for the CLI, the document, the
    report and a re-solve, since it follows from the geometry alone."""
    contours: tuple        # (a, b) contour ids, a < b
    point: np.ndarray      # (3,) x_c
    vertices: tuple        # (r, s): index of x_c in contour a's and contour b's points
    index: int = 0         # rank along the planes' common line, from 0

    @property
    def id(self):
        return crossing_id(self.contours, self.index)

    def to_json(self):
        return {"id": self.id, "contours": list(self.contours), "index": self.index,
                "point": np.asarray(self.point).tolist(), "vertices": list(self.vertices)}


def crossing_id(contours, index):
    """"a-b.k": contour ids a < b, k = index + 1 along their planes' common line."""
    return "%d-%d.%d" % (contours[0], contours[1], index + 1)


@dataclass
class Structure:
    contours: list
    crossings: list
    touches: list = field(default_factory=list)   # near misses reported, not counted

    def subset(self, contour_ids):
        """The sub-structure of the named contours (None: all) and the crossings among them."""
        if contour_ids is None:
            return self
        known = {c.id for c in self.contours}
        unknown = [cid for cid in contour_ids if cid not in known]
        if unknown:
            raise WireWBError("no contour %s; the structure has contours %s"
                              % (", ".join(map(str, unknown)), ", ".join(map(str, sorted(known)))))
        chosen = set(contour_ids)
        return Structure([c for c in self.contours if c.id in chosen],
                         [x for x in self.crossings if set(x.contours) <= chosen],
                         [t for t in self.touches if set(t["contours"]) <= chosen])

    def contour(self, contour_id):
        for contour in self.contours:
            if contour.id == contour_id:
                return contour
        raise KeyError(contour_id)

    def to_json(self):
        return {"units": "mm",
                "contours": [c.to_json() for c in self.contours],
                "crossings": [c.to_json() for c in self.crossings],
                "touches": self.touches}

    @classmethod
    def from_json(cls, data):
        """The Structure of a to_json dictionary."""
        contours = [Contour(int(c["id"]), Plane(c["plane"]["origin"], c["plane"]["normal"]),
                            np.asarray(c["points"], dtype=float).reshape(-1, 3), bool(c["closed"]))
                    for c in data["contours"]]
        crossings = [Crossing(tuple(x["contours"]), np.asarray(x["point"], dtype=float), tuple(x["vertices"]),
                              int(x.get("index", 0))) for x in data["crossings"]]
        return cls(contours, crossings, list(data.get("touches", [])))
