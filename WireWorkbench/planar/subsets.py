"""The largest stable subset of a structure's contours, for when all of them have no
stable order (a real mesh sliced by a few planes gives small islands: ears, legs).

Start from the largest stable partial sequence the search found (every step
of it stands; without one, the first pair that stands, the pairs crossing
most first), layer those contours as a structure of their own, then try to
add each left-out contour back, the ones crossing the kept set most first,
keeping it when the whole still has a stable order.  A contour with fewer
than three crossings into the kept set is never tried: it cannot be held
(layering.stranded_wires).  The result is maximal (no left-out contour can be
added back alone), not proven maximum.
"""
from .report import layer_and_report


def _crossings_into(structure, contour_id, kept):
    return sum(1 for c in structure.crossings
               if contour_id in c.contours and (set(c.contours) - {contour_id}) <= kept)


def _stable_pair(structure, material, friction, window_mm, progress):
    """((LayeringResult, report), solves) of the first pair of contours that stands (two or
    more crossings, the most crossings first), or (None, solves)."""
    counts = {}
    for crossing in structure.crossings:
        counts[tuple(crossing.contours)] = counts.get(tuple(crossing.contours), 0) + 1
    solves = 0
    for pair, count in sorted(counts.items(), key=lambda item: (-item[1], item[0])):
        if count < 2:
            break
        trial = layer_and_report(structure, material, list(pair), friction, window_mm, progress)
        solves += 1
        if trial[0].stable:
            return trial, solves
    return None, solves


def largest_stable_subset(structure, material, result, friction=None, window_mm=None, progress=None):
    """((LayeringResult, report) of the subset, or None when no two contours stand; solves run)."""
    kept = set(result.assembly_order if result.stable else result.partial_order)
    if len(kept) >= 2:
        best, solves = layer_and_report(structure, material, sorted(kept), friction, window_mm, progress), 1
        if not best[0].stable:
            return None, solves
    else:   # not even a pair in the search's partial order: look for one
        best, solves = _stable_pair(structure, material, friction, window_mm, progress)
        if best is None:
            return None, solves
        kept = {c.id for c in best[0].structure.contours}
    remaining = [c.id for c in structure.contours if c.id not in kept]
    while remaining:
        remaining.sort(key=lambda cid: -_crossings_into(structure, cid, kept))
        added = False
        for contour_id in remaining:
            if _crossings_into(structure, contour_id, kept) < 3:
                break
            trial = layer_and_report(structure, material, sorted(kept | {contour_id}), friction, window_mm,
                                     progress)
            solves += 1
            if trial[0].stable:
                kept.add(contour_id)
                remaining.remove(contour_id)
                best, added = trial, True
                break
        if not added:
            break
    return best, solves


def largest_stable_report(structure, result, material, friction=None, window_mm=None, progress=None):
    """(LayeringResult, report) of the largest stable subset found, its report saying under
    "largest_stable_subset" which contours it keeps and leaves out; the given result and
    its report when no two contours stand."""
    best, solves = largest_stable_subset(structure, material, result, friction, window_mm, progress)
    if best is None:
        return result, layer_and_report(structure, material, None, friction, window_mm)[1]
    chosen, report = best
    kept = {c.id for c in chosen.structure.contours}
    all_ids = [c.id for c in structure.contours]
    report["largest_stable_subset"] = {"contours": sorted(kept), "left_out": [i for i in all_ids if i not in kept],
                                       "of": len(all_ids), "solves": solves}
    return chosen, report
