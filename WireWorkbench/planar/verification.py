"""Checks of a layering result (Miguel et al. 2016, section 4.2): every step of the
order re-tested with the paper's own LP test on the realized wires, the wires' own
weight (LP (1) for one load), and the paper's advice on scale."""
import time

import numpy as np

from ..geometry.vectors import diagonal
from . import contact
from .stability import gravity_load, stable_by_basis, stable_under_load

SMALL_SHAPE_DIAMETERS = 30     # below this size, in wire diameters, a shape is too small to build


def verify_steps(result, friction, window_mm):
    """Re-run the paper's basis test on every step of the order (the partial order when
    nothing is stable), on the realized geometry's own pyramids."""
    start = time.perf_counter()
    model = contact.contact_model(result.structure, friction, window_mm)
    signs = [contact.SIGN_OF_CONFIGURATION[d.configuration] for d in result.crossings]
    position = {cid: k for k, cid in enumerate(model.contour_ids)}
    order = result.assembly_order if result.stable else result.partial_order
    steps = []
    for count in range(2, len(order) + 1):
        wires = [position[cid] for cid in order[:count]]
        forces_only = count == 2
        answer = stable_by_basis(model.matrix(signs, wires, forces_only, realized=False),
                                 count, forces_only)
        steps.append({"contours": order[:count], "forces_only": forces_only,
                      "stable": answer.stable, "lps": answer.lps, "conditioning": answer.conditioning})
    return {"order": "assembly_order" if result.stable else "partial_order", "steps": steps,
            "all_stable": bool(steps) and all(s["stable"] for s in steps),
            "seconds": time.perf_counter() - start}, model, signs


def gravity_check(result, material, model, signs):
    """LP (1) for the wires' weight, the first wire of the order standing on the table."""
    if not result.assembly_order:
        return None
    grounded = model.contour_ids.index(result.assembly_order[0])
    load = gravity_load(result.structure, material, model.reference)
    answer = stable_under_load(model.matrix(signs, realized=False), load, grounded=[grounded])
    return {"grounded": result.assembly_order[0], "stable": answer.stable,
            "weight_N": float(np.linalg.norm(load.reshape(-1, 6)[:, :3], axis=1).sum()),
            "contact_force_sum_N": answer.total if answer.stable else None}


def scale_warnings(structure, material):
    """The paper's advice for small models: scale up when the wire is large beside the shape."""
    size = diagonal(np.vstack([c.points for c in structure.contours]))
    if size < SMALL_SHAPE_DIAMETERS * material.diameter_mm:
        return ["the shape is %.3g mm across, only %.1f diameters of %s wire: bends and contacts "
                "cannot be made at this scale; scale the shape up (at least %.0f mm)"
                % (size, size / material.diameter_mm, material.name,
                   SMALL_SHAPE_DIAMETERS * material.diameter_mm)]
    return []
