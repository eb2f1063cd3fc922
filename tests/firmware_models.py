"""Small independent models of the DIY firmwares, written for the tests from their sources.

Each keeps the state its firmware keeps and parses bytes as it does; what it
moves goes to ``moves`` as (op, value) in wire terms: feed mm (from the steps
it makes), bend degrees, rotate degrees.  ``printed`` is what it prints.
Line numbers are those cited in the exporter modules:
ArduinoAscii.ino (FoxDotBuild/DIWirebender), Arduino.txt (diwire/DIWire-Bender),
3dwirebendingmachine.ino (the How To Mechatronics sketch, ArduinoMinas copy);
the FabMo DIWire follows js/bend.js of FabMo/fabmo-bendlist-app.

``GrblBender`` reads G-code as a Grbl bender moves its pin, feed and rotation axes, and
``PinBender`` turns any model's pin moves into the wire they make, from the pin's own physics
and the profile's calibrations inverted here (the arc springback models, independently).

``PtyFirmware`` runs a model behind a pseudo-terminal, resetting it when the
port is opened (an Arduino's DTR auto-reset) and dropping what arrives while
its bootloader runs.
"""
import math
import os
import re
import select
import threading
import time
import tty

import numpy as np


def c_atol(text):
    """C's atoi/atol, as String.toInt() and atoi() read a number: spaces, sign, digits."""
    text = text.lstrip(" \t\n\v\f\r")
    sign, digits = 1, ""
    if text[:1] in "+-" and text[:1]:
        sign, text = (-1 if text[0] == "-" else 1), text[1:]
    for char in text:
        if not char.isdigit():
            break
        digits += char
    return sign * int(digits) if digits else 0


def int16(value):
    return (value + 32768) % 65536 - 32768


class AsciiDiwire:
    """ArduinoAscii.ino: serialEvent() byte by byte into lineBuf, processLine() on CR or LF."""

    ROLLER_MM = 25.4 * .75 * math.pi

    def __init__(self):
        self.moves, self.printed = [], []
        self.line, self.index = "", 0          # the C string in lineBuf, and lineIdx
        self.ccw, self.current_bend, self.current_z = False, 0, 0
        self.split_bend = False                # a bend with no feed since the last one

    def boot(self):
        self.feed(10)                          # loop()'s first pass (:405-411)

    def feed(self, value, direction=1):
        if value == 0:
            return
        self.printed += ["feeding" if direction > 0 else "retracting", "%.2f" % value]
        steps = math.floor(2000.0 * value / self.ROLLER_MM) + 1 if value > 0 else 0
        self.moves.append(("feed", direction * steps * self.ROLLER_MM / 2000.0))

    def serial_byte(self, byte):
        char = chr(byte & 0x7F)
        if char in "\r\n":
            self.process()
            self.index = 0                     # the string itself stays in lineBuf
        else:
            self.line = self.line[:self.index] + char
            self.index += 1

    def process(self):
        text = self.line
        letter, value = text[:1].upper(), c_atol(text[1:])
        if letter == "H" and text[1:2].upper() == "S":
            self.current_bend = self.current_z = 0
        elif letter == "F":
            self.feed(value)
        elif letter == "R":
            self.feed(value, -1)
        elif letter == "B":
            value = max(-120, min(120, value))
            if (value < 0 and not self.ccw) or (value > 0 and self.ccw):
                self.printed += ["Ducking!", "Rotating Pin 45.00", "Direction %d" % self.ccw]
                self.ccw = not self.ccw
            if value:
                self.printed += ["bending", "%.2f" % value]
                if self.moves and self.moves[-1][0] == "bend":
                    self.split_bend = True
                self.moves.append(("bend", float(value)))
            self.current_bend += value
            self.printed.append("Current Angle: %d" % self.current_bend)
        elif letter == "Z":
            if value:
                self.printed.append("Z bending %.2f" % value)
                steps = math.floor(2000.0 * abs(value) / 360) + 1
                self.moves.append(("rotate", math.copysign(steps * 360.0 / 2000, value)))
            self.current_z += value
            self.printed.append("Current Z: %d" % self.current_z)
        else:
            self.printed.append("Unknown Command: %s" % text[:1])


class OriginalDiwire:
    """Arduino.txt: loop() stores a byte and reads (and drops) the next; 127 runs motorrun()."""

    STEP_S, Z_STEP_S = 0.000728, 0.002028

    def __init__(self):
        self.values, self.fieldindex = [0] * 301, 0
        self.ccw = False
        self.moves, self.printed = [], []
        self.seconds = 0.0                     # motion time of the runs so far

    def burst(self, data):
        """Bytes that are all in the receive buffer when loop() comes round."""
        data = list(data)
        while data:
            byte = data.pop(0)
            if (byte + 128) % 256 != 255:
                self.printed.append(str(data.pop(0)) if data else "-1")   # :208
                self.values[self.fieldindex] = self.values[self.fieldindex] * 10 + (byte + 128) % 256
                self.fieldindex += 1
            else:
                self.printed.append("END")
                self.printed += [str(self.values[i] - 128) for i in range(self.fieldindex + 1)]
                self.run()

    def run(self):
        self.seconds += 1.0
        for i in range(self.fieldindex + 1):
            self.seconds += 0.1
            marker, value = self.values[i] - 128, self.values[i + 1] - 128
            if marker == 126 and value > 0:
                steps = math.floor(2000.0 * value / (25.4 * math.pi)) + 1
                self.moves.append(("feed", steps * 25.4 * math.pi / 2000))
                self.seconds += steps * self.STEP_S
            elif marker == 125 and value:
                if (value < 0 and not self.ccw) or (value > 0 and self.ccw):
                    self.ccw = not self.ccw
                    self.seconds += 0.2 + 751 * self.STEP_S
                angle = abs(value)
                if angle <= 90:
                    steps = 6000 * (-.0012 * angle * angle + .5959 * angle + .2452) / 360 + 220
                else:
                    steps = 5960 * (.0044 * angle * angle - .5481 * angle + 57.981) / 360 + 220
                self.seconds += 2 * (math.floor(steps) + 1) * self.STEP_S + 0.1
                if angle > 120 or (self.moves and self.moves[-1][0] in ("bend", "bad bend")):
                    self.moves.append(("bad bend", value))   # uncalibrated, or a split bend
                else:
                    self.moves.append(("bend", float(value)))
            elif marker == 124 and value:
                steps = math.floor(2000.0 * abs(value) / 360) + 1
                self.moves.append(("rotate", math.copysign(steps * 360.0 / 2000, value)))
                self.seconds += steps * self.Z_STEP_S
        steps = math.floor(2000.0 * 50 / (25.4 * math.pi)) + 1                          # feed(50): eject
        self.moves.append(("feed", steps * 25.4 * math.pi / 2000))
        self.seconds += steps * self.STEP_S


class HtmSketch:
    """3dwirebendingmachine.ino: loop() and manual(), one Serial.readString() at a time."""

    def __init__(self, sign_initialised=False):
        self.data_in = ""                      # the global dataIn (:16)
        self.in_manual = False
        self.sign_initialised = sign_initialised
        self.moves, self.printed, self.faults = [], [], []

    def read(self, text):
        """What Serial.readString() returned, in loop() or in manual()."""
        if not self.in_manual:
            if text.startswith("manual"):
                self.printed.append("  // MANUAL MODE //")
                self.in_manual = not self.data_in.startswith("end")    # :430
            return
        self.data_in = text
        if text.startswith("f"):
            dist = c_atol(text[1:])
            self.printed.append("Feed %dmm wire." % dist)
            if int16(dist * 48) != dist * 48:
                self.faults.append("feeder runs away: %d * 48 overflows" % dist)
            else:
                self.moves.append(("feed", dist * 48 / 48.0))
        if text.startswith("b"):
            if text[1:2] == "-":
                angle = c_atol(text[2:])
                self.printed.append("Bend -%d degrees." % angle)
                self.moves.append(("bend", -float(angle)))
            else:
                angle = c_atol(text[1:])
                self.printed.append("Bend %d degrees." % angle)
                self.moves.append(("bend", float(angle)))
            if c_atol(text[2:]) and not self.sign_initialised:            # :510-524
                self.faults.append("%r reaches sign * %d * 16 with sign uninitialised"
                                   % (text, c_atol(text[2:])))
        if text.startswith("z"):
            if text[1:2] == "-":
                angle = c_atol(text[2:])
                self.printed.append("Move Z-Axis -%d degrees." % angle)
                self.moves.append(("rotate", -float(angle)))
            else:
                angle = c_atol(text[1:])
                self.printed.append("Move Z-Axis %d degrees." % angle)
                self.moves.append(("rotate", float(angle)))
        if self.data_in.startswith("end"):
            self.in_manual = False


class FabmoDiwire:
    """g2core on a DIWire calibrated in ``machine_units``, running bend-app style G-code.

    X is the bend pin at absolute positions, Y the feed, Z the duck; every axis
    is calibrated in the machine's units, so a G20/G21 that differs from them
    scales *every* axis, pin and duck included.  A G1 X move to a position
    that is not a clearance bends the wire to that angle (pin offsets 0); the
    pin must start from the clearance of that side (-82 for positive bends,
    -122 for negative, js/bend.js ``_bend``), feeds must start with the pin at
    a clearance (``_feed``), and the pin may change sides only ducked.
    """

    def __init__(self, machine_units="in", clearances=(-82.0, -122.0), duck=180.0):
        self.machine_units, self.clearances, self.duck = machine_units, clearances, duck
        self.moves, self.faults = [], []

    def run(self, text):
        absolute, units, pin, ducked, feed_position = True, self.machine_units, 0.0, False, 0.0
        for raw in text.splitlines():
            code = re.sub(r"\([^)]*\)", "", raw).replace(" ", "").upper()
            words = re.findall(r"([GXYZFM])(-?[\d.]+)", code)
            motion = None
            for letter, value in words:
                if letter == "G" and float(value) in (90, 91):
                    absolute = float(value) == 90
                elif letter == "G" and float(value) in (20, 21):
                    units = "in" if float(value) == 20 else "mm"
                elif letter == "G":
                    motion = int(float(value))
            # a value in the file's units, in the units the axes are calibrated in
            to_machine = 1.0 if units == self.machine_units else (1 / 25.4 if units == "mm" else 25.4)
            for letter, value in words:
                value = float(value) * to_machine
                if letter == "Y":
                    delta = value if not absolute else value - feed_position
                    feed_position += delta
                    if pin not in self.clearances:
                        self.faults.append("fed with the pin at %g" % pin)
                    mm = delta * (25.4 if self.machine_units == "in" else 1.0)
                    self.moves.append(("feed", mm))
                elif letter == "Z":
                    ducked = abs(value - self.duck) < 1e-6
                elif letter == "X":
                    if motion == 1 and value not in self.clearances:
                        side = self.clearances[0] if value > 0 else self.clearances[1]
                        if pin != side:
                            self.faults.append("bend to %g from %g, not from clearance %g" % (value, pin, side))
                        self.moves.append(("bend", value))
                    elif pin in self.clearances and value in self.clearances and value != pin and not ducked:
                        self.faults.append("pin crossed the wire without ducking, %g to %g" % (pin, value))
                    pin = value


class PtyFirmware:
    """A model behind the master side of a pty; ``kind`` is "ascii", "binary" or "htm".

    Opening the port resets the board (a new model, unless ``reset_on_open`` is
    False); the first ``boot_s`` of input after that is lost (the bootloader).
    For "htm" a command is what arrives before ``read_timeout`` of silence.
    """

    def __init__(self, kind, factory, reset_on_open=True, boot_s=0.15, read_timeout=0.05):
        self.kind, self.factory, self.reset_on_open = kind, factory, reset_on_open
        self.boot_s, self.read_timeout = boot_s, read_timeout
        self.master, slave = os.openpty()
        tty.setraw(slave)
        self.port = os.ttyname(slave)
        os.close(slave)                        # open only while the sender has it
        self.model, self.models, self.byte_times = None, [], []
        self.lost = b""
        self._running = True
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _emit(self, start):
        lines = self.model.printed[start:]
        if lines:
            os.write(self.master, "".join(line + "\r\n" for line in lines).encode())

    def _loop(self):
        poller = select.poll()
        poller.register(self.master, select.POLLIN)
        is_open, booted_at, pending, last = False, 0.0, b"", 0.0
        while self._running:
            events = dict(poller.poll(5))
            hung_up = bool(events.get(self.master, 0) & select.POLLHUP)
            if not hung_up and not is_open:
                is_open = True
                if self.reset_on_open or self.model is None:
                    self.model = self.factory()
                    self.models.append(self.model)
                    booted_at = time.monotonic() + self.boot_s
                    pending = b""
            elif hung_up:
                is_open = False
                time.sleep(0.005)
                continue
            now = time.monotonic()
            if booted_at and now >= booted_at:
                booted_at = 0.0
                start = len(self.model.printed)
                if hasattr(self.model, "boot"):
                    self.model.boot()
                self._emit(start)
            if events.get(self.master, 0) & select.POLLIN:
                try:
                    data = os.read(self.master, 256)
                except OSError:
                    continue
                if booted_at:
                    self.lost += data          # the bootloader has the port
                    continue
                self.byte_times += [now] * len(data)
                start = len(self.model.printed)
                if self.kind == "ascii":
                    for byte in data:
                        self.model.serial_byte(byte)
                elif self.kind == "binary":
                    self.model.burst(data)
                else:
                    pending, last = pending + data, now
                self._emit(start)
            if self.kind == "htm" and pending and now - last >= self.read_timeout:
                start = len(self.model.printed)
                self.model.read(pending.decode())
                pending = b""
                self._emit(start)

    def close(self):
        self._running = False
        self._thread.join(timeout=1)
        os.close(self.master)


class GrblBender:
    """A G-code bender as Grbl moves it: X the pin about the outlet, Y the feed, Z the rotation
    (grbl-bender's axes, units 1), G90/G91.  A pin that goes out and back with no feed is a
    stroke ("bend", furthest pin angle); wire fed while the pin is out is ("held", (mm, pin))."""

    def __init__(self):
        self.moves = []

    def run(self, text):
        absolute, position = True, {"X": 0.0, "Y": 0.0, "Z": 0.0}
        stroke, held = 0.0, False
        for raw in text.splitlines():
            code = re.sub(r"\([^)]*\)", "", raw).replace(" ", "").upper()
            words = dict((letter, float(value)) for letter, value in re.findall(r"([GXYZ])(-?[\d.]+)", code)
                         if letter != "G")
            for value in re.findall(r"G(\d+)", code):
                if int(value) in (90, 91):
                    absolute = int(value) == 90
            for axis in ("Y", "Z", "X"):
                if axis not in words:
                    continue
                new = words[axis] if absolute else position[axis] + words[axis]
                delta, position[axis] = new - position[axis], new
                if axis == "Y" and delta:
                    if abs(position["X"]) > 1e-9:
                        held = True
                        self.moves.append(("held", (delta, position["X"])))
                    else:
                        self.moves.append(("feed", delta))
                elif axis == "Z" and delta:
                    self.moves.append(("rotate", delta))
                elif axis == "X":
                    if abs(new) > abs(stroke):
                        stroke = new
                    if abs(new) < 1e-9:
                        if not held and stroke:
                            self.moves.append(("bend", stroke))
                        stroke, held = 0.0, False


class PinBender:
    """The wire that pin moves make, from physics written for the tests, not the exporters' code.

    The made wire is a rigid body in the machine frame (outlet at 0, leaving along +x): a feed
    pushes it out along +x, a stroke turns it about the outlet's z axis by the turn the wire
    keeps, a rotation turns it about x, wire fed past a held pin comes out an arc.  Read from
    its start, the wire runs toward the outlet (-x) with the bend plane's normal -z, which is
    bend_program.replay's frame (heading, side = normal x heading, normal).  The pin meets the wire where the wire crosses the circle of the
    pin distance (found by bisection), so a stroke's turn is what its part past that contact
    keeps.  The profile's calibrations are inverted here by bisection on their raw numbers:
    the single bend's line, the per-strike table (steady pin angle less the steady contact of a
    polygon of L_in chords, linear in the turn), the interpolated table (pin angle against curvature) or the
    derived formulas of arc_springback's docstring.  A stroke is a strike when another stroke
    is less than L_min of feed away.
    """

    def __init__(self, machine):
        line = machine.springback or {}
        self.scale, self.offset = line.get("scale", 1.0), line.get("offset_deg", 0.0)
        pin = machine.extra.get("simulation", {}).get("pin", {})
        self.distance = pin.get("distance_mm", machine.min_feed_mm)
        self.min_feed = machine.min_feed_mm
        arcs = machine.extra.get("arc_springback", {})
        self.interpolated, self.strike = arcs.get("interpolated"), arcs.get("strike")
        if self.strike:
            self.increment = self.strike.get("increment_mm", machine.strike_increment_mm)

    @staticmethod
    def bisect(function, target, low, high):
        """x in [low, high] with function(x) = target, function rising."""
        if not function(low) - 1e-9 <= target <= function(high) + 1e-9:
            raise ValueError("%g outside %g..%g" % (target, function(low), function(high)))
        for _ in range(60):
            middle = (low + high) / 2
            low, high = (middle, high) if function(middle) < target else (low, middle)
        return (low + high) / 2

    def crossing(self, points):
        """Polar angle (deg) where a polyline from the outlet first reaches the pin distance."""
        for a, b in zip(points[:-1], points[1:]):
            if math.hypot(*b[:2]) >= self.distance:
                t = self.bisect(lambda s: math.hypot(*(a[:2] + s * (b[:2] - a[:2]))), self.distance, 0.0, 1.0)
                point = a + t * (b - a)
                return math.degrees(math.atan2(point[1], point[0]))
        return 0.0

    def steady_crossing(self, turn):
        """psi of a long series of strikes of ``turn`` deg, L_in apart: a polygon from the outlet."""
        polygon, heading = [np.zeros(3)], 0.0
        while math.hypot(*polygon[-1][:2]) < self.distance and len(polygon) < 1000:
            polygon.append(polygon[-1] + self.increment * np.array([math.cos(heading), math.sin(heading), 0.0]))
            heading += math.radians(turn)
        return self.crossing(polygon)

    def strike_stroke(self, turn):
        """The stroke past contact for a turn a strike: the single bend's line, or the measured
        strikes' steady pin angle less their steady contact, linear in the turn between them."""
        if not self.strike:
            return self.scale * turn + self.offset
        if not hasattr(self, "_strike_table"):
            turns = [math.degrees(2 * math.atan(self.increment / (2 * r))) for r in self.strike["radius_mm"]]
            strokes = [pin - self.steady_crossing(t) for pin, t in zip(self.strike["pin_deg"], turns)]
            order = np.argsort(turns)
            self._strike_table = np.array(turns)[order], np.array(strokes)[order]
        return float(np.interp(turn, *self._strike_table))

    def kept_turn(self, stroke, strike):
        size = abs(stroke)
        if strike and self.strike:     # within the turns the table measured
            turns = [math.degrees(2 * math.atan(self.increment / (2 * r))) for r in self.strike["radius_mm"]]
            turn = self.bisect(self.strike_stroke, size, min(turns), max(turns))
        elif strike:
            turn = max(0.0, (size - self.offset) / self.scale)
        else:
            turn = (size - self.offset) / self.scale
        return math.copysign(turn, stroke)

    def held_radius(self, pin):
        pin = abs(pin)
        if self.interpolated:
            curvatures = 1.0 / np.array(self.interpolated["radius_mm"], float)
            pins = np.array(self.interpolated["pin_deg"], float)
            order = np.argsort(curvatures)
            function = lambda kappa: np.interp(kappa, curvatures[order], pins[order])
            return 1.0 / self.bisect(function, pin, curvatures.min(), curvatures.max())
        slope = self.distance * (0.5 + (self.scale - 1) / 3)
        function = lambda kappa: math.degrees(math.atan(kappa * slope + 2 * math.radians(self.offset) / 3))
        return 1.0 / self.bisect(function, pin, 0.0, 10.0)

    def strikes(self, moves):
        flags, last, fed = [False] * len(moves), None, 0.0
        for index, (op, value) in enumerate(moves):
            if op == "feed":
                fed += value
            elif op == "bend":
                if last is not None and 0 < fed < self.min_feed - 1e-9:
                    flags[index] = flags[last] = True
                last, fed = index, 0.0
            elif op == "held":
                last, fed = None, 0.0
        return flags

    def make(self, moves):
        """(end point, end heading) of the wire made, in the wire's own start frame."""
        points = [np.zeros(3)]
        frame = np.diag([-1.0, 1.0, -1.0])   # rows: the start's heading, side, bend-plane normal
        start = np.zeros(3)

        def turn(axis, degrees):
            nonlocal points, frame, start
            c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
            i, j = [(1, 2), (2, 0), (0, 1)][axis]
            rotation = np.eye(3)
            rotation[i, i], rotation[i, j], rotation[j, i], rotation[j, j] = c, -s, s, c
            points, frame, start = [rotation @ p for p in points], frame @ rotation.T, rotation @ start

        def feed(mm):
            nonlocal points, start
            shift = np.array([mm, 0.0, 0.0])
            points, start = [np.zeros(3)] + [p + shift for p in points], start + shift
            for index, point in enumerate(points):      # the pin meets only the wire out to its circle
                if math.hypot(*point[:2]) > self.distance:
                    points = points[:index + 1]
                    break

        for (op, value), strike in zip(moves, self.strikes(moves)):
            if op == "feed":
                feed(value)
            elif op == "rotate":
                turn(0, value)
            elif op == "bend":
                turn(2, self.kept_turn(value - self.crossing(points), strike))
            elif op == "held":
                length, pin = value
                radius = self.held_radius(pin)
                pieces = max(1, int(math.ceil(math.degrees(length / radius) / 0.25)))
                piece = math.copysign(math.degrees(length / pieces / radius), pin)
                for _ in range(pieces):   # chords whose ends lie on the arc
                    turn(2, piece / 2)
                    feed(2 * radius * math.sin(math.radians(abs(piece)) / 2))
                    turn(2, piece / 2)
        return frame @ (np.zeros(3) - start), frame @ np.array([-1.0, 0.0, 0.0])
