"""Per-wire results of a layered structure, keyed by contour id: what the later stages
(fitting, bend programs, rest shapes) take one wire at a time.

Each entry is a plain dict, so later stages add keys without changing its readers.
"""
import numpy as np


def wire_results(result):
    """{contour id: {"contour": id, "step": insertion step from 1 (None when the wire is
    not in the order), "closed", "points" (n, 3) mm of the wire with its contact pyramids
    realized, "modified": its points moved, "crossings": ids of its active crossings}}."""
    order = result.assembly_order if result.stable else result.partial_order
    step_of = {contour_id: step for step, contour_id in enumerate(order, start=1)}
    modified = set(result.modified_contours)
    wires = {}
    for contour in result.structure.contours:
        wires[contour.id] = {
            "contour": contour.id,
            "step": step_of.get(contour.id),
            "closed": bool(contour.closed),
            "points": np.asarray(contour.points, dtype=float),
            "modified": contour.id in modified,
            "crossings": [d.id for d in result.crossings if d.active and contour.id in d.contours],
        }
    return wires


def in_order(wires):
    """The wires of wire_results in insertion order (those placed)."""
    return sorted((w for w in wires.values() if w["step"] is not None), key=lambda w: w["step"])
