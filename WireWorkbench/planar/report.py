"""The planar report: one plain dictionary (report.json) and its text, the same whichever
way the layering ran (wirewb planar, the document's solve, the tests).

The dictionary's keys stay stable; later stages add keys.  It holds the
layering result, the step-by-step re-check with the paper's own basis test
on the realized wires (verification.verify_steps), the gravity check, the
scale advice and, when no stable order exists, the partial order, blocking
wires and crossings (by their stable ids) and advice.  The wires stage adds, per
wire, "machine_bending": whether the machine makes its bend program as designed
or which points a person must bend after it (Tune-It's search, tuneit/plan.py).
"""
from . import verification as verification_of


def planar_report(result, material, friction, window_mm):
    """The report dictionary of a layering.LayeringResult."""
    verification, model, signs = verification_of.verify_steps(result, friction, window_mm)
    report = {
        "stable": result.stable,
        "assembly_order": result.assembly_order,
        "crossings": [d.to_json() for d in result.crossings],
        "search": result.search,
        "timings": dict(result.timings, verification=verification["seconds"]),
        "metric": result.metric,
        "modified_contours": result.modified_contours,
        "material": {"name": material.name, "friction": friction},
        "window_mm": window_mm,
        "verification": {k: verification[k] for k in ("order", "steps", "all_stable")},
        "gravity": verification_of.gravity_check(result, material, model, signs),
        "warnings": verification_of.scale_warnings(result.structure, material),
    }
    if not result.stable:
        report["partial_order"] = result.partial_order
        report["blocking_wires"] = result.blocking_wires
        report["blocking_crossings"] = [
            {"id": result.crossings[k].id, "contours": list(result.crossings[k].contours),
             "point": result.crossings[k].point} for k in result.blocking_crossings]
        report["advice"] = result.advice
    return report


def default_name(contour_id):
    return "contour %d" % contour_id


def report_lines(report, name=default_name):
    """The report as text lines; name(contour id) -> how to call a contour (document labels)."""
    def names(ids):
        return ", ".join(name(i) for i in ids) or "none"

    lines = []
    if report.get("layering_stable", report["stable"]):     # the order, whether or not the wires hold
        lines.append("stable; insert in this order: " + names(report["assembly_order"]))
    else:
        lines.append("no stable order found; the largest stable partial sequence: "
                     + names(report["partial_order"]))
        lines.append("blocking: " + names(report["blocking_wires"]))
        lines.extend(report["advice"])
    active = [c for c in report["crossings"] if c["active"]]
    lines.append("%d of %d crossings active; largest deviation e_c %.3f"
                 % (len(active), len(report["crossings"]), report["metric"]["max"]))
    lines.extend("crossing %s: %s on top, %s" % (c["id"], name(c["top"]), c["modification"]) for c in active)
    search = report["search"]
    proof = ("optimal" if search["optimal"] else "not proven optimal" if search.get("gap") is None
             else "within %.3g of the optimum" % search["gap"])
    lines.append("search: %d nodes, %d LPs, %.3f s, %s" % (search["nodes"], search["lps"],
                                                           report["timings"]["layering"], proof))
    check = report["verification"]
    for step in check["steps"]:
        lines.append("re-check, %s: %s with the paper's basis test (%d LPs)"
                     % (names(step["contours"]), "stands" if step["stable"] else "DOES NOT stand",
                        step["lps"]))
    if report.get("gravity"):
        gravity = report["gravity"]
        lines.append("own weight, %s on the table: %s" % (name(gravity["grounded"]),
                                                         "held" if gravity["stable"] else "NOT held"))
    if "holds" in report:      # the wires as made (Miguel 4.3, 4.4): hold or not, and why
        holds = report["holds"]
        lines.append("the wires as made %s" % ("hold (gravity factor %s, margin %s)"
                                                % (report.get("gravity_factor"), report.get("margin"))
                                                if holds["stable"] else "do NOT hold"))
        lines.extend("  %s" % reason for reason in holds.get("reasons", []))
    lines.extend(machine_bending_lines(report, name))
    lines.extend("warning: %s" % w for w in report["warnings"])
    return lines


def machine_bending_lines(report, name=default_name):
    """Per wire: made by the machine as designed, or the points to tune (where along the wire,
    the machine's angle and the design's), or why no tuning frees it."""
    if report.get("machine_bending_skipped"):
        return ["machine bending not simulated: %s" % report["machine_bending_skipped"]]
    lines = []
    for entry in report.get("wires", []):
        check = entry.get("machine_bending")
        if check is None:
            continue
        where = "%s on %s" % (name(entry["id"]), report.get("machine", "the machine"))
        if check["as_designed"]:
            lines.append("%s: made as designed (no collision)" % where)
        elif check["untunable"]:
            lines.append("%s: CANNOT be made: %s" % (where, check["untunable"]))
        else:
            lines.append("%s: collides as designed (%s); tune %d point(s), a person bends them back: %s"
                         % (where, check["collision"], len(check["tuned_points"]), "; ".join(
                             "bend %d at %.1f mm, machine %.1f deg, design %.1f deg"
                             % (p["bend"], p["s"], p["machine_angle"], p["target_angle"])
                             for p in check["tuned_points"])))
    return lines


def layer_and_report(structure, material, contour_ids=None, friction=None, window_mm=None, progress=None):
    """(LayeringResult, report) for the named contours (None: all) of a Structure."""
    from .layering import solve_for_material
    result, friction, window_mm = solve_for_material(structure.subset(contour_ids), material, friction,
                                                     window_mm, progress)
    return result, planar_report(result, material, friction, window_mm)
