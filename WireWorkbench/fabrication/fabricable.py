"""What a machine can leave in the wire: the one rule the fitter, the exporters, the tuner and
the planar pipeline share (Tune-It 3.1, Miguel et al. 5.1).

- The largest bend: the pin turns at most alpha_max (the profile's ``max_bend_deg``) and the wire
  springs back from there (the profile's single-bend line, single_bend.compensate), so the
  largest angle the wire keeps is the inverse of that line at alpha_max, and never more than the
  pin's turn (the simulator's kept angle).  grbl-bender, 110 deg, scale 1.08, offset 1.5 deg:
  (110 - 1.5) / 1.08 = 100.46 deg.
- The pin distance d: a bend right after an arc (or bend) that has curved the wire out to the
  pin is made from the pin's contact with that curved wire (exporters.common.commanded_values);
  turning back against the curve it would need the pin on the far side of the wire, so the
  exporters refuse it.  Between a curve and a turn the other way the wire must run straight for
  d: arc_springback.pin_distance, the distance the exporters' check uses.  So every line is at
  least max(L_min, d) long (min_line_mm; d <= L_min on every built-in profile): a shorter one
  after a bend would leave the wire curved out to the pin for a turn back at its end.
- A bend the same way right after an arc starts from the pin's contact with the curved wire, so
  the pin has that much less of alpha_max to turn: each degree of contact costs 1 / scale of
  kept bend (the single-bend line; exact for scale >= 1, on the safe side below).  The contact
  after an arc of radius R is at most asin(d / 2R), the polar angle about the outlet of the
  point of a circle through the outlet at distance d (contact_after_arc).
"""
from dataclasses import dataclass

import numpy as np

from .arc_springback import pin_distance
from .single_bend import springback, uncompensate


# a held arc is made (arc_springback.OutletWire.hold) of 0.5 deg chords inside the circle, which
# meet the pin's circle a little further round: at most 0.008 deg more, measured over R 20-120 mm
HELD_CHORDS_DEG = 0.05


@dataclass(frozen=True)
class Fabricable:
    max_bend_deg: float      # the largest bend the wire keeps (springback included)
    pin_distance_mm: float   # straight wire needed between a curve and a turn the other way
    kept_per_pin_deg: float  # kept bend lost per degree the pin starts past its rest (contact)
    min_line_mm: float       # the shortest straight feed between bends: L_min and d


def kept_bend(turn_deg, machine):
    """The bend (deg, >= 0) the wire keeps after the pin turns turn_deg >= 0 (the inverse of the
    single-bend line), never more than the turn itself."""
    return max(0.0, min(turn_deg, uncompensate(turn_deg, machine)))


def largest_kept_bend(machine):
    """The largest angle (deg) the wire keeps after springback at the pin's largest turn."""
    return kept_bend(machine.max_bend_deg, machine)


def fabricable(machine):
    """The Fabricable limits of a profiles.Machine (springback validated on the way)."""
    distance = pin_distance(machine)
    return Fabricable(largest_kept_bend(machine), distance, 1.0 / springback(machine)[0],
                      max(machine.min_feed_mm, distance))


def circle_contact(radius, distance):
    """Polar angle (deg) about the outlet at which a circle of ``radius`` mm (scalar or array)
    through the outlet meets the pin's circle of radius ``distance``: asin(d / 2R), 90 deg once
    the pin's circle holds the whole circle."""
    return np.degrees(np.arcsin(np.minimum(1.0, distance / (2.0 * np.asarray(radius, float)))))


def contact_after_arc(radius, distance):
    """Bound (deg) on the pin's contact angle with the wire an arc of ``radius`` mm (scalar or
    array) leaves at the outlet, the pin ``distance`` mm out: asin(d / 2R), 90 deg once the pin's
    circle holds the whole circle (a shorter arc, its straight line behind it, curves the wire
    out to the pin less)."""
    return circle_contact(radius, distance) + HELD_CHORDS_DEG
