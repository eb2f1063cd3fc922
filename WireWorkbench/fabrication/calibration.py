"""Machine and material parameters from measurements (Miguel et al. 2016, sections 5.1 and 5.2).

- Springback (5.1): bends commanded at known angles, the angles the wire keeps
  measured; a least-squares line measured = s * commanded + c, inverted to
  commanded = scale * wanted + offset with scale = 1 / s, offset = -c / s
  (the machine profile's "springback", which the exporters apply).  CSV columns
  commanded_deg, measured_deg.
- Bending stiffness (5.2, eq. (13)): a wire clamped horizontally, a load hung
  at its tip, the centre line measured per load frame.  At every interior
  node v the elastic torque of eq. (10) for a straight rest shape,
  k_b * phi_v with phi_v = (4 / l_bar_v) tan(a_v / 2)(1 + tan^2(a_v / 2)),
  must balance the load's moment about v, tau_v = (x_v - x_tip) m g (see
  planar/rest_shape.py for the signs):  minimize_kb sum_F sum_v (k_b phi_v -
  tau_v)^2, so k_b = sum phi tau / sum phi^2.  CSV columns frame, load_g,
  x_mm, y_mm (nodes from the clamp to the tip, in order), and optionally
  permanent_set_mm (how far the unloaded wire stayed from straight after
  that load): frames past the plastic limit are left out, and the largest
  clamp moment of a frame without set is the maximum torque (the paper's
  plastic limit).  The wire's own weight is neglected beside the loads.
- Friction (5.2): a V-shaped rod on a rod on a tilting plate slides at angle
  alpha: mu = tan(alpha), from the mean of the measured angles.  CSV column
  angle_deg.
"""
import csv
import math
from dataclasses import dataclass

import numpy as np

from ..errors import WireWBError
from ..units import mm_to_m

GRAVITY = 9.81
SET_TOLERANCE_MM = 0.5


def read_columns(path, required, optional=()):
    """{column: [float]} of a CSV file with a header row."""
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            rows = list(csv.DictReader(handle))
    except OSError as exc:
        raise WireWBError("cannot read %s: %s" % (path, exc.strerror)) from None
    if not rows:
        raise WireWBError("%s has no measurements (a header row and one row per measurement)" % path)
    missing = [c for c in required if c not in rows[0]]
    if missing:
        raise WireWBError("%s lacks the column(s) %s; it needs %s" % (path, ", ".join(missing),
                                                                      ", ".join(required)))
    columns = {}
    for name in list(required) + [c for c in optional if c in rows[0]]:
        values = []
        for line, row in enumerate(rows, start=2):
            try:
                value = float(row[name])
            except (TypeError, ValueError):
                raise WireWBError("%s line %d: %s must be a number, got %r" % (path, line, name, row[name])) from None
            if not math.isfinite(value):
                raise WireWBError("%s line %d: %s must be finite" % (path, line, name))
            values.append(value)
        columns[name] = values
    return columns


@dataclass
class Springback:
    scale: float
    offset_deg: float
    rms_deg: float          # residual of the line, measured angles
    count: int


def fit_springback(commanded, measured):
    commanded, measured = np.asarray(commanded, float), np.asarray(measured, float)
    if len(commanded) < 2 or np.ptp(commanded) == 0:
        raise WireWBError("springback needs at least two different commanded angles")
    slope, intercept = np.polyfit(np.abs(commanded), np.abs(measured), 1)
    if slope <= 0:
        raise WireWBError("the measured angles do not grow with the commanded ones; check the columns")
    residual = np.abs(measured) - (slope * np.abs(commanded) + intercept)
    offset = -intercept / slope
    if offset < -1e-9:
        raise WireWBError("the fit says the wire bends further than commanded (offset %.2f deg); the "
                          "exporters only over-bend: check the measurements" % offset)
    return Springback(float(1.0 / slope), float(max(offset, 0.0)), float(np.sqrt(np.mean(residual ** 2))),
                      len(commanded))


@dataclass
class Stiffness:
    bending_stiffness_Nm2: float
    max_torque_Nm: object     # None without permanent-set measurements
    rms_torque_Nm: float
    frames: int
    frames_used: int


def _frames(columns):
    frames = {}
    for k, frame in enumerate(columns["frame"]):
        frames.setdefault(frame, []).append(k)
    return frames


def fit_stiffness(columns, set_tolerance_mm=SET_TOLERANCE_MM):
    """k_b by eq. (13) and the plastic limit, from read_columns of a cantilever series."""
    phis, taus, clamp_moments = [], [], []
    used = 0
    frames = _frames(columns)
    for frame, rows in frames.items():
        loads = {columns["load_g"][k] for k in rows}
        if len(loads) != 1:
            raise WireWBError("frame %g has several loads; one load per frame" % frame)
        force = mm_to_m(loads.pop()) * GRAVITY         # grams -> kg is the same factor 1e-3
        points = mm_to_m(np.array([[columns["x_mm"][k], columns["y_mm"][k]] for k in rows]))
        if len(points) < 3:
            raise WireWBError("frame %g has %d nodes; at least 3 along the wire" % (frame, len(points)))
        moment = (points[-1, 0] - points[0, 0]) * force
        permanent = max(columns["permanent_set_mm"][k] for k in rows) if "permanent_set_mm" in columns else 0.0
        if permanent > set_tolerance_mm:
            continue                                    # past the plastic limit: not elastic
        clamp_moments.append(moment)
        used += 1
        e1, e2 = points[1:-1] - points[:-2], points[2:] - points[1:-1]
        turns = np.arctan2(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0], np.einsum("ij,ij->i", e1, e2))
        l_bar = 0.5 * (np.linalg.norm(e1, axis=1) + np.linalg.norm(e2, axis=1))
        half = np.tan(0.5 * turns)
        phis.append(4.0 / l_bar * half * (1.0 + half ** 2))
        taus.append((points[1:-1, 0] - points[-1, 0]) * force)
    if not used:
        raise WireWBError("every frame shows a permanent set above %.2f mm: no elastic frame to fit"
                          % set_tolerance_mm)
    phi, tau = np.concatenate(phis), np.concatenate(taus)
    if not np.any(phi):
        raise WireWBError("the wire does not bend in any frame: add loads")
    stiffness = float(phi @ tau / (phi @ phi))
    if stiffness <= 0:
        raise WireWBError("the fitted stiffness is not positive: y must be measured upward and the "
                          "nodes listed from the clamp to the tip")
    max_torque = float(max(abs(m) for m in clamp_moments)) if "permanent_set_mm" in columns else None
    return Stiffness(stiffness, max_torque, float(np.sqrt(np.mean((stiffness * phi - tau) ** 2))),
                     len(frames), used)


def fit_friction(angles_deg):
    angles = np.asarray(angles_deg, float)
    if not len(angles) or np.any((angles <= 0) | (angles >= 90)):
        raise WireWBError("tilt angles must be between 0 and 90 degrees")
    return float(np.tan(np.radians(angles.mean()))), float(np.tan(np.radians(angles)).std())
