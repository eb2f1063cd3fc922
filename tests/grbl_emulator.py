"""A Grbl 1.1 controller on the far end of a real pseudo-terminal, for the sender tests.

It behaves as Grbl's documentation and source describe the parts a sender
depends on (grbl/grbl doc/markdown/interface.md; serial.c, protocol.c,
gcode.c): a 128-byte receive ring buffer that holds 127 bytes and drops what
does not fit; an 80-byte line buffer (a line of more than 79 characters,
spaces and comments removed, is refused with error:11); real-time bytes
``?`` ``!`` ``~`` and Ctrl-X picked off before the buffer; ``ok`` once a line
is in the planner (15 blocks); ``G4``, ``M0`` and ``M2`` wait for the planner to
drain, and M0 holds (Hold:0) until ``~`` before its ``ok``; a soft reset while
moving raises ALARM:3; in alarm, G-code gets error:9 until ``$X``; ``$I``
answers the build info (empty by default, as on a stock board), ``$$`` the
settings (Grbl's generic defaults unless ``settings`` {number: value} says otherwise).  Motions take
``move_seconds`` each; ``line_seconds`` is how long the controller takes to parse
each line (a slow controller: lines wait in the receive buffer meanwhile, and the
status says Idle while no motion is planned); ``reply_latency`` delays every reply
as a USB serial adapter's latency timer does (0: none).

Faults for the tests, by 1-based number of the received line: ``error_at``
{n: code} answers error:code; ``alarm_at`` {n: code} raises ALARM:code;
``silent_after`` n stops answering anything after line n; ``mute_at`` n carries
line n out but from then on sends nothing, not even its ``ok`` (a line in
flight that the machine made); ``drop_after`` n
closes the link on receiving line n (as a USB unplug does); ``reset_after`` n
resets the controller on receiving line n (a brown-out: buffers lost, banner).

Everything it saw is kept: ``received`` (lines taken from the buffer, in
order), ``executed`` (motion lines finished), ``status_polls`` (times of ``?``),
``overflowed`` (bytes dropped), ``resets_while_moving``.
"""
import os
import re
import select
import threading
import time
import tty

BANNER = b"\r\nGrbl 1.1h ['$' for help]\r\n"
RX_CAPACITY = 127          # RX_BUFFER_SIZE 128, a ring buffer keeps one slot free
LINE_LIMIT = 79            # LINE_BUFFER_SIZE 80 with the terminating zero
PLANNER_BLOCKS = 15
# what $$ reports on a board flashed with Grbl 1.1h's generic defaults (defaults.h)
STOCK_SETTINGS = {0: 10, 1: 25, 2: 0, 3: 0, 4: 0, 5: 0, 6: 0, 10: 1, 11: 0.010, 12: 0.002, 13: 0, 20: 0,
                  21: 0, 22: 0, 23: 0, 24: 25.0, 25: 500.0, 26: 250, 27: 1.0, 30: 1000, 31: 0, 32: 0,
                  100: 250.0, 101: 250.0, 102: 250.0, 110: 500.0, 111: 500.0, 112: 500.0,
                  120: 10.0, 121: 10.0, 122: 10.0, 130: 200.0, 131: 200.0, 132: 200.0}
_WORD = re.compile(r"([A-Z])([-+]?(?:\d+\.?\d*|\.\d+))")


class GrblEmulator:
    def __init__(self, build_info="", move_seconds=0.002, error_at=None,
                 alarm_at=None, silent_after=None, mute_at=None, drop_after=None, reset_after=None, boot_banner=True,
                 reply_latency=0.0, line_seconds=0.0, settings=None):
        self.build_info = build_info
        self.settings = {**STOCK_SETTINGS, **(settings or {})}
        self.move_seconds, self.reply_latency, self.line_seconds = move_seconds, reply_latency, line_seconds
        self._next_line_at = 0.0
        self._outbox = []             # (due time, bytes) replies on their way
        self.error_at, self.alarm_at = dict(error_at or {}), dict(alarm_at or {})
        self.silent_after, self.drop_after, self.reset_after = silent_after, drop_after, reset_after
        self.mute_at = mute_at
        self.master, self._slave = os.openpty()
        tty.setraw(self._slave)
        self.port = os.ttyname(self._slave)
        self.received, self.executed, self.status_polls = [], [], []
        self.overflowed = 0
        self.resets_while_moving = 0
        self._rx = bytearray()
        self._planner = []            # motion lines waiting or running
        self._block_end = None        # when the running block finishes
        self._waiting_sync = None     # "G4", "M0" or "M2" line waiting for the planner to drain
        self._m0_hold = False
        self.state = "Idle"
        self.silent = False
        self._lock = threading.Lock()
        self._running = True
        if boot_banner:
            self._send(BANNER)
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    # -- test API ----------------------------------------------------------------------
    def close(self):
        self._running = False
        self._thread.join(timeout=2)
        for fd in (self.master, self._slave):
            if fd is not None:
                try:
                    os.close(fd)
                except OSError:
                    pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- the controller ----------------------------------------------------------------
    def _send(self, data):
        if not self.silent:
            self._outbox.append((time.monotonic() + self.reply_latency, data))
            self._deliver(time.monotonic())

    def _deliver(self, now):
        while self._outbox and self._outbox[0][0] <= now and self.master is not None:
            _, data = self._outbox.pop(0)
            try:
                os.write(self.master, data)
            except OSError:
                pass

    def _loop(self):
        while self._running:
            try:
                ready, _, _ = select.select([self.master], [], [], 0.0005)
                data = os.read(self.master, 1024) if ready else b""
            except OSError:
                data = b""            # no one on the other end yet
            for byte in data:
                self._byte(byte)
                if not self._running:
                    return
            self._run_planner(time.monotonic())
            self._take_lines()
            self._deliver(time.monotonic())

    def _byte(self, byte):
        if self.silent:
            return
        if byte == 0x3F:                               # ?
            self.status_polls.append(time.monotonic())
            self._send(b"<%s|MPos:0.000,0.000,0.000|FS:0,0>\r\n" % self.state.encode())
        elif byte == 0x21:                             # !
            if self.state == "Run":
                self.state = "Hold:0"                  # decelerates at once at these speeds
        elif byte == 0x7E:                             # ~
            if self.state.startswith("Hold"):
                self.state = "Run" if self._planner else "Idle"
                if self._m0_hold:
                    self._m0_hold, self._waiting_sync = False, None
                    self._send(b"ok\r\n")
        elif byte == 0x18:                             # Ctrl-X
            self._reset()
        elif len(self._rx) < RX_CAPACITY:
            self._rx.append(byte)
        else:
            self.overflowed += 1

    def _reset(self):
        moving = self.state == "Run"
        self._rx.clear()
        self._planner.clear()
        self._block_end, self._waiting_sync, self._m0_hold = None, None, False
        self._send(BANNER)
        if moving:
            self.resets_while_moving += 1
            self.state = "Alarm"
            self._send(b"ALARM:3\r\n[MSG:Reset to continue]\r\n")
        else:
            self.state = "Idle"

    def _run_planner(self, now):
        """Finish every block whose time is up; each starts when the previous one ends."""
        while self._planner and self.state in ("Idle", "Run"):
            self.state = "Run"
            if self._block_end is None:
                self._block_end = now + self.move_seconds
            if now < self._block_end:
                return
            self.executed.append(self._planner.pop(0))
            self._block_end = self._block_end + self.move_seconds if self._planner else None
        if not self._planner and self.state == "Run":
            self.state = "Idle"

    def _take_lines(self):
        if self.silent:
            return
        if self._waiting_sync:
            if self._planner or self.state != "Idle":
                return                                 # still moving, or held at an M0
            if self._waiting_sync == "M0":
                self._m0_hold, self.state = True, "Hold:0"
                return
            self._waiting_sync = None
            self._send(b"ok\r\n")
        while b"\n" in self._rx and len(self._planner) < PLANNER_BLOCKS and not self._waiting_sync:
            now = time.monotonic()
            if now < self._next_line_at:
                return
            self._next_line_at = now + self.line_seconds
            raw, _, rest = bytes(self._rx).partition(b"\n")
            self._rx = bytearray(rest)
            self._line(raw.decode("ascii", errors="replace").strip("\r"))
            if not self._running or self.silent:
                return

    def _line(self, text):
        self.received.append(text)
        number = len(self.received)
        if number == self.drop_after:
            self._running = False
            os.close(self.master)
            self.master = None
            os.close(self._slave)
            self._slave = None
            return
        if number == self.reset_after:
            self._reset()
            return
        if self.silent_after is not None and number > self.silent_after:
            self.silent = True
            return
        if number == self.mute_at:
            self.silent = True        # the line below still runs; its ok is never sent
        if number in self.error_at:
            self._send(b"error:%d\r\n" % self.error_at[number])
            return
        if number in self.alarm_at:
            self._planner.clear()
            self.state = "Alarm"
            self._send(b"ALARM:%d\r\n" % self.alarm_at[number])
            return
        code = re.sub(r"\([^)]*\)|;.*", "", text).replace(" ", "").upper()
        if len(code) > LINE_LIMIT:
            self._send(b"error:11\r\n")
        elif code == "$I":
            self._send(b"[VER:1.1h.20190825:%s]\r\n[OPT:V,15,128]\r\nok\r\n" % self.build_info.encode())
        elif code == "$$":
            self._send(b"".join(b"$%d=%s\r\n" % (number, ("%g" % value if float(value).is_integer() else
                                                           "%.3f" % value).encode())
                                for number, value in sorted(self.settings.items())) + b"ok\r\n")
        elif code == "$X":
            self.state = "Idle"
            self._send(b"[MSG:Caution: Unlocked]\r\nok\r\n")
        elif code.startswith("$"):
            self._send(b"error:3\r\n")
        elif self.state == "Alarm" and code:
            self._send(b"error:9\r\n")
        elif not code:
            self._send(b"ok\r\n")
        else:
            self._gcode(text, code)

    def _gcode(self, text, code):
        words = _WORD.findall(code)
        if _WORD.sub("", code):
            self._send(b"error:1\r\n" if re.search(r"[A-Z](?![-+.\d])", code) else b"error:2\r\n")
            return
        codes = {(letter, float(value)) for letter, value in words if letter in "GM"}
        if {("G", 4), ("M", 0), ("M", 2)} & codes:
            self._waiting_sync = "M0" if ("M", 0) in codes else "sync"
            return
        if any(letter in "XYZABC" for letter, _ in words):
            self._planner.append(text)
            if self.state == "Idle":
                self.state = "Run"
        self._send(b"ok\r\n")


def _code_at(text):
    """'24:20' -> (24, 20): a fault on received line 24 with code 20."""
    number, _, code = text.partition(":")
    return int(number), int(code or 20)


def _interrupt(*_):
    raise KeyboardInterrupt


def main(argv=None):
    """Run the emulator on a pseudo-terminal until Ctrl-C; send to the port it prints."""
    import argparse
    import signal
    parser = argparse.ArgumentParser(description="A Grbl 1.1 controller on a pseudo-terminal, with faults "
                                                 "on demand (line numbers count every line received, $I first)")
    parser.add_argument("--build-info", default="", help="what $I reports (default: empty, as a stock board)")
    parser.add_argument("--move-seconds", type=float, default=0.2, help="duration of each motion (0.2)")
    parser.add_argument("--line-seconds", type=float, default=0.0, help="time to parse each line (a slow controller)")
    parser.add_argument("--reply-latency", type=float, default=0.0, help="delay of every reply (USB latency timer)")
    parser.add_argument("--error-at", type=_code_at, action="append", default=[], metavar="N[:CODE]",
                        help="answer line N with error:CODE (20)")
    parser.add_argument("--alarm-at", type=_code_at, action="append", default=[], metavar="N[:CODE]",
                        help="raise ALARM:CODE (1) on line N")
    parser.add_argument("--silent-after", type=int, metavar="N", help="answer nothing after line N")
    parser.add_argument("--mute-at", type=int, metavar="N", help="carry out line N, then answer nothing")
    parser.add_argument("--drop-after", type=int, metavar="N", help="close the link on receiving line N")
    parser.add_argument("--reset-after", type=int, metavar="N", help="reset (brown-out) on receiving line N")
    args = parser.parse_args(argv)
    emulator = GrblEmulator(build_info=args.build_info, move_seconds=args.move_seconds,
                            line_seconds=args.line_seconds, reply_latency=args.reply_latency,
                            error_at=dict(args.error_at), alarm_at=dict(args.alarm_at),
                            silent_after=args.silent_after, mute_at=args.mute_at,
                            drop_after=args.drop_after, reset_after=args.reset_after)
    print("Grbl emulator on %s (Ctrl-C to stop)" % emulator.port, flush=True)
    for number in (signal.SIGINT, signal.SIGTERM):     # SIGINT too: a background job ignores it
        signal.signal(number, _interrupt)
    try:
        while emulator._running:
            time.sleep(0.1)
    except KeyboardInterrupt:
        pass
    finally:
        emulator.close()
    print("received %d lines, executed %d motions" % (len(emulator.received), len(emulator.executed)))
    for text in emulator.executed:
        print("  ran  %s" % text)


if __name__ == "__main__":
    main()
