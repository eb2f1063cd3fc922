"""Contact pyramids and M (Miguel 4.1), the paper's basis test and the single-LP test (4.2)."""
import itertools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from WireWorkbench.errors import WireWBError
from WireWorkbench.geometry.structure import Contour, Crossing, Plane, Structure
from WireWorkbench.planar import contact, stability
from WireWorkbench.planar.generate import ellipsoid_structure
from WireWorkbench.profiles import load_material
from WireWorkbench.units import mm_to_m

SPHERE = (100.0, 100.0, 100.0)
STEEL_MU = 0.32


def great_circles(normals, samples=64):
    return ellipsoid_structure(SPHERE, [Plane((0, 0, 0), n) for n in normals], samples)


def two_rings():
    return great_circles([(0, 0, 1), (1, 0, 0)])


def three_rings():
    return great_circles([(0, 0, 1), (1, 0, 0), (0, 1, 0)])


# -- contact model (4.1) ---------------------------------------------------------------

def test_bisector_and_contact_angle_follow_the_paper():
    # a right-angle corner: e_{r-1} along +x, e_r along +y
    bisector, alpha = contact.bisector_and_angle(np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
    assert np.allclose(bisector, np.array([-1, 1, 0]) / np.sqrt(2))
    assert alpha == pytest.approx(np.pi / 2)
    straight, alpha = contact.bisector_and_angle(np.array([1.0, 0, 0]), np.array([2.0, 0, 0]))
    assert straight is None and alpha == pytest.approx(np.pi)
    assert np.allclose(contact.in_plane_normal(np.array([1.0, 0, 0]), np.array([0, 0, 1.0])), [0, -1, 0])


def test_realized_pyramid_is_widened_by_friction_and_aligned_with_the_planes_line():
    model = contact.contact_model(three_rings(), STEEL_MU, 15.0)
    for crossing in model.crossings:
        # force on the lower wire a when b is on top points inward, along -t
        cosines = crossing.pyramid @ -crossing.line
        half_angles = np.arccos(np.clip(cosines, -1, 1))
        expected = [(np.pi - side.contact_angle) / 2 + np.arctan(STEEL_MU) for side in crossing.sides]
        assert sorted(half_angles) == pytest.approx(sorted(expected * 2), abs=1e-9)
        # two vectors in each wire's plane
        for side in crossing.sides:
            assert np.sum(np.abs(crossing.pyramid @ side.normal) < 1e-12) == 2


def test_columns_of_M_are_internal_forces():
    model = contact.contact_model(three_rings(), STEEL_MU, 15.0)
    matrix = model.matrix(np.ones(len(model.crossings)))
    per_wire = matrix.reshape(model.wire_count, 6, -1)
    assert np.allclose(per_wire.sum(axis=0), 0.0, atol=1e-12)   # sum of forces and of torques
    # torque rows: (x_c - x_0) x f with x_0 the centroid, in metres
    crossing = model.crossings[0]
    wire_a = crossing.sides[0].wire
    lever = mm_to_m(crossing.point) - model.reference
    assert np.allclose(matrix[6 * wire_a + 3:6 * wire_a + 6, 0], np.cross(lever, matrix[6 * wire_a:6 * wire_a + 3, 0]))


def test_friction_comes_from_the_material_profile():
    assert contact.friction_widening(load_material("steel-3mm").friction) == pytest.approx(np.arctan(0.32))
    assert contact.friction_widening(load_material("brass-3mm").friction) == pytest.approx(np.arctan(0.23))
    with pytest.raises(WireWBError, match="non-negative"):
        contact.friction_widening(-0.1)


def test_load_basis_is_the_papers_L_plus_the_negative_sum():
    basis = stability.load_basis(3)
    assert basis.shape == (18, 13)
    L = basis[:, :12]
    for i, j in itertools.product(range(18), range(12)):
        expected = 1 if i == j else (-1 if i % 6 == j % 6 and i >= 12 else 0)
        assert L[i, j] == expected
    assert np.allclose(basis[:, 12], -L.sum(axis=1))
    assert np.allclose(basis.reshape(3, 6, -1).sum(axis=0), 0)     # loads in equilibrium


# -- known answers ---------------------------------------------------------------------

def test_two_rings_turn_about_their_common_line_but_hold_for_forces():
    model = contact.contact_model(two_rings(), STEEL_MU, 15.0)
    stable_force_orientations = []
    for signs in itertools.product((-1, 1), repeat=2):
        full = model.matrix(signs)
        for test in (stability.stable_by_single_lp, stability.stable_by_basis):
            answer = test(full, 2)
            assert not answer.stable and answer.rank == 5 and answer.dimension == 6
            assert answer.conditioning < 1e-12          # the free turn is a zero singular value
        forces = model.matrix(signs, forces_only=True)
        assert stability.stable_by_basis(forces, 2, True).stable == \
            stability.stable_by_single_lp(forces, 2, True).stable
        if stability.stable_by_single_lp(forces, 2, True).stable:
            stable_force_orientations.append(signs)
    # the same ring outside at both crossings squeezes the other: those two orientations hold
    tops = [tuple(c.contours[0 if s < 0 else 1] for c, s in zip(model.crossings, signs))
            for signs in stable_force_orientations]
    assert len(tops) == 2 and all(a == b for a, b in tops)
    assert stability.stable_by_single_lp(model.matrix(stable_force_orientations[0], forces_only=True),
                                         2, True).conditioning > 0.1
    # the free motion: opposite torques about the common line (the x = z = 0 axis, y)
    twist = np.zeros(12)
    twist[4], twist[10] = 1.0, -1.0
    assert not stability.stable_under_load(model.matrix(stable_force_orientations[0]), twist).stable


def test_three_great_circles_hold_when_two_pairs_squeeze():
    model = contact.contact_model(three_rings(), STEEL_MU, 15.0)
    pairs = [(0, 1), (2, 3), (4, 5)]       # each pair of circles crosses twice, on one line
    for signs in itertools.product((-1, 1), repeat=6):
        tops = [c.contours[0 if s < 0 else 1] for c, s in zip(model.crossings, signs)]
        squeezing = sum(tops[i] == tops[j] for i, j in pairs)
        matrix = model.matrix(signs)
        single = stability.stable_by_single_lp(matrix, 3)
        assert single.stable == stability.stable_by_basis(matrix, 3).stable
        assert single.stable == (squeezing >= 2), (signs, squeezing)


def test_null_crossings_drop_their_columns():
    model = contact.contact_model(three_rings(), STEEL_MU, 15.0)
    assert model.matrix([1, 1, 0, 0, 1, 1]).shape == (18, 16)
    assert model.matrix([1, 1, 0, 0, 1, 1], wires=[0, 1], forces_only=True).shape == (6, 8)


# -- gravity, LP (1) for one load --------------------------------------------------------

def test_gravity_load_is_the_wires_weight():
    steel = load_material("steel-3mm")
    structure = three_rings()
    model = contact.contact_model(structure, steel.friction, 15.0)
    load = stability.gravity_load(structure, steel, model.reference)
    ring = structure.contours[0].points
    length_m = np.linalg.norm(np.roll(ring, -1, axis=0) - ring, axis=1).sum() / 1000
    weight = steel.density_kg_m3 * np.pi * 0.0015 ** 2 * length_m * 9.81
    assert weight == pytest.approx(0.341, abs=0.002)           # N, a 628 mm steel ring of 3 mm
    assert np.allclose(load.reshape(3, 6)[:, :3], [[0, 0, -weight]] * 3, rtol=1e-9)
    assert np.allclose(load.reshape(3, 6)[:, 3:], 0, atol=1e-12)   # centred rings: no torque
    held = stability.stable_under_load(model.matrix([1, 1, 1, 1, 1, 1]), load, grounded=[0])
    assert held.stable and held.total > 0
    with pytest.raises(WireWBError, match="does not balance"):
        stability.stable_under_load(model.matrix([1, 1, 1, 1, 1, 1]), load)


# -- the single-LP test agrees with the paper's basis test -------------------------------

def random_structure(rng, wire_count, max_per_pair=2):
    """Contours through random crossing points on their planes' common lines.

    Each contour is a closed polygon in its plane through its crossing points
    and a few more, ordered by angle about their mean.
    """
    normals = rng.normal(size=(wire_count, 3))
    origins = rng.normal(scale=20.0, size=(wire_count, 3))
    planes = [Plane(o, n) for o, n in zip(origins, normals)]
    on_wire = {k: [] for k in range(wire_count)}
    crossings = []
    for i, j in itertools.combinations(range(wire_count), 2):
        line = np.cross(planes[i].normal, planes[j].normal)
        line /= np.linalg.norm(line)
        system = np.array([planes[i].normal, planes[j].normal, line])
        base = np.linalg.solve(system, [planes[i].normal @ planes[i].origin,
                                        planes[j].normal @ planes[j].origin, 0.0])
        for offset in rng.uniform(-100, 100, size=rng.integers(0, max_per_pair + 1)):
            point = base + offset * line
            crossings.append([i, j, point])
            on_wire[i].append((len(crossings) - 1, point))
            on_wire[j].append((len(crossings) - 1, point))
    contours, vertex = [], {}
    for k, plane in enumerate(planes):
        u = np.cross(plane.normal, np.eye(3)[np.argmin(np.abs(plane.normal))])
        u /= np.linalg.norm(u)
        v = np.cross(plane.normal, u)
        extra = plane.origin + rng.uniform(-120, 120, size=(4, 1)) * u + rng.uniform(-120, 120, size=(4, 1)) * v
        points = [p for _, p in on_wire[k]] + list(extra)
        keys = [c for c, _ in on_wire[k]] + [None] * len(extra)
        centre = np.mean(points, axis=0)
        angle = [np.arctan2((p - centre) @ v, (p - centre) @ u) for p in points]
        order = np.argsort(angle)
        for position, index in enumerate(order):
            if keys[index] is not None:
                vertex[(k, keys[index])] = position
        contours.append(Contour(k + 1, plane, np.array(points)[order], True))
    structure_crossings = [Crossing((i + 1, j + 1), p, (vertex[(i, c)], vertex[(j, c)]))
                           for c, (i, j, p) in enumerate(crossings)]
    return Structure(contours, structure_crossings)


def compare_tests_on_random_structure(rng):
    wire_count = int(rng.integers(2, 4))
    forces_only = bool(wire_count == 2 or rng.random() < 0.3)
    # torques need more crossings to hold at all: give them more, and fewer null ones
    structure = random_structure(rng, wire_count, int(rng.integers(1, 4) if forces_only else rng.integers(2, 5)))
    if not structure.crossings:
        return None
    model = contact.contact_model(structure, float(rng.uniform(0.0, 0.6)), 1.0)
    signs = rng.choice([-1, 0, 1, 1] if forces_only else [-1, 1], size=len(model.crossings))
    matrix = model.matrix(signs, forces_only=forces_only)
    single = stability.stable_by_single_lp(matrix, wire_count, forces_only)
    basis = stability.stable_by_basis(matrix, wire_count, forces_only)
    assert single.stable == basis.stable, (wire_count, forces_only, single, basis)
    return forces_only, single.stable


def test_single_lp_and_basis_tests_agree_on_1000_random_structures():
    rng = np.random.default_rng(20161)
    outcomes = []
    while len(outcomes) < 1000:
        outcome = compare_tests_on_random_structure(rng)
        if outcome is not None:
            outcomes.append(outcome)
    stable = sum(held for _, held in outcomes)
    held_with_torques = sum(held for forces_only, held in outcomes if not forces_only)
    # both kinds well represented, also stability with torques (measured: 200 and 88)
    assert stable >= 150 and len(outcomes) - stable >= 150 and held_with_torques >= 50


@settings(max_examples=60, deadline=None)
@given(st.integers(min_value=0, max_value=2 ** 32 - 1))
def test_single_lp_and_basis_tests_agree_property(seed):
    compare_tests_on_random_structure(np.random.default_rng(seed))


def test_stability_inputs_are_checked():
    with pytest.raises(ValueError, match="rows"):
        stability.stable_by_single_lp(np.zeros((12, 4)), 3)
    empty = Structure([Contour(1, Plane((0, 0, 0), (0, 0, 1)), np.eye(3), True)], [])
    with pytest.raises(WireWBError, match="no crossings"):
        contact.contact_model(empty, STEEL_MU, 15.0)
