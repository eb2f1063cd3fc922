"""Slicing speed: straddling-edge OCC sections against FreeCAD's own tools, in one process.

Input: the built-in blob refined to 50,880 triangles (the size FREECAD-NOTES
timed), the shared Blub fish (14,208 triangles) when present, and the blob
refined to 1,001,112 triangles (written to a temporary OBJ and read back),
each cut by 8 planes.  Each method is timed over the same 8 planes after
loading the mesh:
  ours   the whole slice path from the loaded mesh: mesh -> numpy once, the
         edge report (open or non-manifold), per plane the edges that cross it
         intersected with OCC and chained into loops, loop cleaning, crossings
         (cad.slicing.mesh_source + geometry.sectioning.slice_source)
  occ    Part.Shape.makeShapeFromMesh of the whole mesh, then Shape.slice per plane
         (not run at 1 M triangles: it takes minutes)
  mesh   Mesh.crossSections of all 8 planes (FreeCAD's mesh-only cut, no OCC)
Ratios are occ/ours (speed-up) and ours/mesh (slowdown; goal at 1 M
triangles: within 3 times).  Best of 3 for ours and mesh; one run for occ.
The growth exponent of ours over triangles (the two blob sizes) is printed,
and the peak memory of one run of ours (tracemalloc).
"""
import math
import os
import sys
import tempfile
import time
import tracemalloc


sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from WireWorkbench.cad.freecad_env import import_freecad  # noqa: E402

FreeCAD = import_freecad()
import Mesh  # noqa: E402
import Part  # noqa: E402

from WireWorkbench.cad.shapes import mesh_arrays  # noqa: E402
from WireWorkbench.cad.slicing import mesh_source  # noqa: E402
from WireWorkbench.geometry.meshgen import blob, write_obj  # noqa: E402
from WireWorkbench.geometry.sectioning import slice_source  # noqa: E402
from WireWorkbench.geometry.structure import Plane  # noqa: E402

SHARED = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "..", "shared", "data")


def eight_planes(points):
    low, high = points.min(axis=0), points.max(axis=0)
    centre = (low + high) / 2 + (high - low) * 0.0123
    normals = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (1, -1, 0), (0, 1, 1), (1, 0, 1), (1, 1, 1)]
    return [Plane(centre, n) for n in normals]


def best_of(runs, fn):
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - start)
    return min(times), value


def bench(label, mesh, with_occ=True):
    points, triangles = mesh_arrays(mesh)
    planes = eight_planes(points)

    def ours():
        return slice_source(mesh_source(*mesh_arrays(mesh)), planes)

    def occ():
        shape = Part.Shape()
        shape.makeShapeFromMesh(mesh.Topology, 1e-7)
        return [shape.slice(FreeCAD.Vector(*p.normal), float(p.origin @ p.normal)) for p in planes]

    def mesh_cut():
        return mesh.crossSections([(FreeCAD.Vector(*p.origin), FreeCAD.Vector(*p.normal)) for p in planes], 1e-6)

    t_ours, sliced = best_of(3, ours)
    t_mesh, sections = best_of(3, mesh_cut)
    loops = [sum(1 for index in sliced.plane_of_contour.values() if index == k) for k in range(len(planes))]
    assert loops == [len(s) for s in sections], (loops, [len(s) for s in sections])
    t_occ = None
    if with_occ:
        t_occ, wires = best_of(1, occ)
        assert loops == [len(w) for w in wires]
    tracemalloc.start()
    ours()
    peak = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    return (label, mesh.CountFacets, sum(loops), t_ours, t_occ, t_mesh, peak)


def million_triangle_blob():
    points, triangles = blob(rings=709, segments=707)
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "blob-1m.obj")
        write_obj(path, points, triangles)
        return Mesh.Mesh(path)


def main():
    points, triangles = blob(rings=160, segments=160)
    rows = [bench("blob (generated)", Mesh.Mesh([[tuple(points[i]) for i in t] for t in triangles]))]
    fish = os.path.join(SHARED, "meshes", "blub_fish.obj")
    if os.path.exists(fish):
        rows.append(bench("blub_fish.obj", Mesh.Mesh(fish)))
    rows.append(bench("blob, 1 M triangles (generated)", million_triangle_blob(), with_occ=False))
    print("| mesh | triangles | loops (8 planes) | ours (whole slice path) | whole OCC shape | "
          "Mesh.crossSections | OCC / ours | ours / crossSections | peak memory (ours) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for label, facets, loops, t_ours, t_occ, t_mesh, peak in rows:
        print("| %s | %d | %d | %.3f s | %s | %.3f s | %s | %.1fx | %.0f MB |"
              % (label, facets, loops, t_ours, "%.2f s" % t_occ if t_occ else "-", t_mesh,
                 "%.0fx faster" % (t_occ / t_ours) if t_occ else "-", t_ours / t_mesh, peak))
    blobs = [r for r in rows if r[0].startswith("blob")]
    exponent = math.log(blobs[-1][3] / blobs[0][3]) / math.log(blobs[-1][1] / blobs[0][1])
    print("\ngrowth exponent of ours over triangles (blob rows): %.2f" % exponent)


if __name__ == "__main__":
    main()
