"""Closed triangle meshes with known geometry, for examples and tests."""
import numpy as np


def uv_sphere(radius=1.0, rings=24, segments=48, centre=(0.0, 0.0, 0.0)):
    """A closed UV sphere: (points (N, 3), triangles (T, 3)), outward orientation."""
    theta = np.linspace(0, np.pi, rings + 1)[1:-1]
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring_points = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1)
    points = np.vstack([[0, 0, 1], ring_points.reshape(-1, 3), [0, 0, -1]]) * radius + centre
    south = len(points) - 1
    tris = []
    for j in range(segments):
        k = (j + 1) % segments
        tris.append((0, 1 + j, 1 + k))
        last = 1 + (rings - 2) * segments
        tris.append((south, last + k, last + j))
    for i in range(rings - 2):
        for j in range(segments):
            k = (j + 1) % segments
            a, b = 1 + i * segments + j, 1 + i * segments + k
            c, d = a + segments, b + segments
            tris.extend([(a, c, d), (a, d, b)])
    return points, np.array(tris, dtype=np.int64)


def blob(rings=48, segments=96):
    """The built-in example: a smooth egg-shaped body with a head, about 100 x 70 x 80 mm.

    A sphere displaced radially by a few low-frequency bumps, so slices give
    organic, non-circular contours that still cross cleanly.
    """
    points, triangles = uv_sphere(1.0, rings, segments)
    x, y, z = points.T
    radius = (1.0 + 0.18 * np.exp(-((x - 0.7) ** 2 + (z - 0.5) ** 2) * 4.0)
              - 0.10 * np.exp(-(z + 0.9) ** 2 * 6.0) + 0.06 * np.cos(3 * np.arctan2(y, x)) * (1 - z ** 2))
    scaled = points * radius[:, None] * np.array([50.0, 35.0, 40.0]) + np.array([0.0, 0.0, 40.0])
    return scaled, triangles


def write_obj(path, points, triangles, comment=""):
    with open(path, "w", encoding="utf-8") as handle:
        if comment:
            handle.write("# %s\n" % comment)
        for p in points:
            handle.write("v %.6f %.6f %.6f\n" % tuple(p))
        for t in triangles:
            handle.write("f %d %d %d\n" % tuple(t + 1))
