"""Length, rotation, angle (LRA) table: the bend data tube and wire CAM systems import.

The LRA (also "YBC") convention of tube bending: one row per bend with the
straight length L fed before it, the rotation R of the bend plane since the
previous bend and the bend angle A, plus the centre-line radius CLR of the
bend (0 here for a sharp bend at the pin, the arc's radius for an arc); a last
row with A = 0 carries the straight end.  The table is geometry, as the bend
program is: no springback, which the other CAM applies for its own machine;
the machine's limits are still checked.  Columns: L_mm, R_deg, A_deg, CLR_mm.
A table holds one wire: a cut can only come last.

``form``: "signed" (the default) keeps the bend program's signs, A negative
for a bend the other way; "ybc" is the usual tube-bending form, A always
positive and a bend the other way made by turning the plane 180 degrees more,
with R from 0 to 360.  Both describe the same wire.
"""
import csv
import io
import math

from ...errors import WireWBError
from . import common

NAME = "lra"
DESCRIPTION = "length, rotation, angle (LRA) table as CSV"
EXTENSION = ".csv"
BINARY = False
COMPENSATED = False  # geometry only: the table gives the angles the wire ends with
PROTOCOL = ""
COLUMNS = ("L_mm", "R_deg", "A_deg", "CLR_mm")
DEFAULTS = {"decimals": 3, "form": "signed"}


def settings(machine):
    return common.format_settings(machine, NAME, DEFAULTS, {
        "decimals": common.decimal_places,
        "form": lambda v: None if v in ("signed", "ybc") else "must be \"signed\" or \"ybc\""})


def ybc(table):
    """Rows with unsigned A: a negative bend becomes a positive one in the plane turned 180 deg."""
    rows_, flipped = [], False
    for length, rotation, angle, radius in table:
        turn = rotation
        if angle and (angle < 0) != flipped:
            flipped = not flipped
            turn += 180.0
        rows_.append((length, turn % 360.0 if angle else rotation, abs(angle), radius))
    return rows_


def rows(program, machine):
    common.machine_ops(program, machine)   # the limits hold for any CAM's machine too
    table, length, rotation = [], 0.0, 0.0
    for index, step in enumerate(program.steps):
        if step.op == "feed":
            length += step.length
        elif step.op == "rotate":
            rotation += step.angle
        elif step.op in ("bend", "arc"):
            radius = step.radius if step.op == "arc" and step.angle else 0.0
            if step.op == "arc" and not step.angle:
                length += step.length
                continue
            table.append((length, rotation, step.angle, radius))
            length, rotation = 0.0, 0.0
        elif index + 1 < len(program.steps):
            raise WireWBError("step %d (cut): an LRA table holds one wire and this program goes on "
                              "after the cut; export each wire separately" % index)
    if length or rotation:
        table.append((length, rotation, 0.0, 0.0))
    return table


def render(program, machine, header=True, timestamp=None):
    cfg = settings(machine)
    decimals = cfg["decimals"]
    out = io.StringIO()
    if header:
        for line in common.header_lines(program, machine, NAME, None, timestamp):
            out.write("# %s\n" % line)
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    table = rows(program, machine)
    for row in ybc(table) if cfg["form"] == "ybc" else table:
        writer.writerow([common.number(value, decimals) for value in row])
    return out.getvalue()


def parse(text, machine):
    """Operations of an LRA table: arcs come back as (op "arc", (length, angle))."""
    data = [line for line in text.splitlines() if line.strip() and not line.startswith("#")]
    reader = csv.reader(data)
    head = next(reader, None)
    if head is None or tuple(cell.strip() for cell in head) != COLUMNS:
        raise WireWBError("not an LRA table: the first row must be %s" % ",".join(COLUMNS))
    ops = []
    for number_, row in enumerate(reader, 2):
        try:
            length, rotation, angle, radius = (float(cell) for cell in row)
        except ValueError:
            raise WireWBError("LRA row %d: expected four numbers, got %r" % (number_, row)) from None
        if length:
            ops.append(("feed", length))
        if rotation:
            ops.append(("rotate", rotation))
        if angle and radius:
            ops.append(("arc", (radius * abs(math.radians(angle)), angle)))
        elif angle:
            ops.append(("bend", angle))
    return ops
