"""Unit conversion in one place: mm and degrees outside, SI inside the mechanics."""

MM = 1e-3  # metres per millimetre


def mm_to_m(value):
    return value * MM
