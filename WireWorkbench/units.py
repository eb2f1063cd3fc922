"""Unit conversion in one place: mm and degrees outside, SI inside the mechanics."""
import math

MM = 1e-3  # metres per millimetre


def mm_to_m(value):
    return value * MM


def m_to_mm(value):
    return value / MM


def deg_to_rad(value):
    return value * math.pi / 180.0


def rad_to_deg(value):
    return value * 180.0 / math.pi
