"""Slicing speed: straddling-edge OCC sections against FreeCAD's own tools, in one process.

Input: the built-in blob refined to 50,880 triangles (the size FREECAD-NOTES
timed) and the shared Blub fish (14,208 triangles) when present, each cut by
8 planes.  Each method is timed over the same 8 planes after loading the mesh:
  ours   mesh -> numpy, then per plane the edges that cross it intersected with
         OCC and chained into loops (cad.slicing.section_mesh_occ)
  occ    Part.Shape.makeShapeFromMesh of the whole mesh, then Shape.slice per plane
  mesh   Mesh.crossSections of all 8 planes (FreeCAD's mesh-only cut, no OCC)
Ratios are occ/ours (speed-up) and ours/mesh (slowdown).  Best of 3 for ours
and mesh; one run for occ (it takes seconds).
"""
import os
import sys
import time


sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from WireWorkbench.cad.freecad_env import import_freecad  # noqa: E402

FreeCAD = import_freecad()
import Mesh  # noqa: E402
import Part  # noqa: E402

from WireWorkbench.cad.shapes import mesh_arrays  # noqa: E402
from WireWorkbench.cad.slicing import section_mesh_occ  # noqa: E402
from WireWorkbench.geometry.meshgen import blob  # noqa: E402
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


def bench(label, mesh):
    points, triangles = mesh_arrays(mesh)
    planes = eight_planes(points)

    def ours():
        pts, tris = mesh_arrays(mesh)
        return [section_mesh_occ(pts, tris, plane) for plane in planes]

    def occ():
        shape = Part.Shape()
        shape.makeShapeFromMesh(mesh.Topology, 1e-7)
        return [shape.slice(FreeCAD.Vector(*p.normal), float(p.origin @ p.normal)) for p in planes]

    def mesh_cut():
        return mesh.crossSections([(FreeCAD.Vector(*p.origin), FreeCAD.Vector(*p.normal)) for p in planes], 1e-6)

    t_ours, loops = best_of(3, ours)
    t_mesh, sections = best_of(3, mesh_cut)
    t_occ, wires = best_of(1, occ)
    assert [len(x) for x in loops] == [len(w) for w in wires] == [len(s) for s in sections]
    return (label, mesh.CountFacets, sum(len(x) for x in loops), t_ours, t_occ, t_mesh)


def main():
    points, triangles = blob(rings=160, segments=160)
    rows = [bench("blob (generated)", Mesh.Mesh([[tuple(points[i]) for i in t] for t in triangles]))]
    fish = os.path.join(SHARED, "meshes", "blub_fish.obj")
    if os.path.exists(fish):
        rows.append(bench("blub_fish.obj", Mesh.Mesh(fish)))
    print("| mesh | triangles | loops (8 planes) | ours | whole OCC shape | Mesh.crossSections "
          "| OCC / ours | ours / crossSections |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for label, facets, loops, t_ours, t_occ, t_mesh in rows:
        print("| %s | %d | %d | %.3f s | %.2f s | %.3f s | %.0fx faster | %.1fx slower |"
              % (label, facets, loops, t_ours, t_occ, t_mesh, t_occ / t_ours, t_ours / t_mesh))


if __name__ == "__main__":
    main()
