"""wirewb send: stream a bend program to a bending machine over a serial port (or dry-run it)."""
import signal
import sys

from ..errors import WireWBError
from ..fabrication import bend_program, serial_link
from ..fabrication.serial_link.sender import STREAMED


def add_parser(subparsers):
    parser = subparsers.add_parser("send", help="send a bend program to a machine over a serial port")
    parser.add_argument("program", nargs="?", help="bend program (JSON)")
    parser.add_argument("--port", help="serial port or pyserial URL (/dev/ttyUSB0, COM3, socket://host:port)")
    parser.add_argument("--protocol", choices=sorted(STREAMED),
                        help="firmware dialect (default: the machine profile's format)")
    parser.add_argument("--machine", help="machine profile (default: the program's machine if it speaks the protocol, "
                             "else the protocol's own machine; grbl when nothing names one)")
    parser.add_argument("--resume-from", type=int, default=0, metavar="STEP",
                        help="start at this program step, after a fault (the step the fault report names)")
    parser.add_argument("--checked", action="store_true",
                        help="with --resume-from: you looked at the wire and STEP is the first step the "
                             "machine did not make (needed after a fault left a step uncertain)")
    parser.add_argument("--dry-run", action="store_true",
                        help="replay the exact lines in the simulator instead of opening a port")
    parser.add_argument("--character-counting", action="store_true",
                        help="Grbl: keep its 128-byte receive buffer full instead of one line at a time")
    parser.add_argument("--continue-at-cuts", action="store_true",
                        help="do not wait for Enter at a cut (for a machine with its own cutter)")
    parser.add_argument("--verbose", action="store_true", help="print every line sent and received")
    parser.add_argument("--list-ports", action="store_true", help="list the serial ports and exit")
    parser.set_defaults(run=run)


class ProgressLine:
    """One updating line on a terminal, one line per step otherwise."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.last = None

    def __call__(self, progress):
        done = progress.last_step + 1
        bar = "#" * (20 * done // max(progress.total_steps, 1))
        text = "[%-20s] step %d/%d  line %d/%d  %s" % (bar, done, progress.total_steps,
                                                     progress.lines_done, progress.total_lines, progress.state)
        if self.tty:
            self.stream.write("\r" + text.ljust(78))
            self.stream.flush()
        elif (done, progress.state) != self.last:
            self.stream.write(text + "\n")
        self.last = (done, progress.state)

    def close(self):
        if self.tty:
            self.stream.write("\n")


def continue_at_cut(message):
    print("\n%s: continuing (--continue-at-cuts)" % message, file=sys.stderr)
    return True


def ask_operator(message):
    print("\n%s: press Enter to continue, or type a and Enter to abort" % message, file=sys.stderr)
    try:
        return input().strip().lower() != "a"
    except EOFError:
        return False


def run(args):
    if args.list_ports:
        ports = serial_link.list_ports()
        for device, description, hwid in ports:
            print("%s\t%s\t%s" % (device, description, hwid))
        if not ports:
            print("no serial ports found")
        return 0
    if not args.program:
        raise WireWBError("give the bend program to send (or --list-ports)")
    program = bend_program.load(args.program)
    machine, why = serial_link.send_machine(program, args.protocol, args.machine)
    print("machine %s: %s" % (machine.name, why))
    progress = ProgressLine()
    if args.dry_run:
        outcome, report = serial_link.dry_run(program, machine, args.protocol, args.resume_from, progress)
        progress.close()
        for key, value in report.items():
            print("  %s: %s" % (key, value))
        print(outcome.message)
        return 0
    if not args.port:
        raise WireWBError("give --port (see --list-ports), or --dry-run")
    control = serial_link.Control()
    previous = signal.signal(signal.SIGINT, lambda *_: control.request("abort"))
    log = (lambda direction, text: print("%s %s" % (direction, text), file=sys.stderr)) if args.verbose else None
    try:
        outcome = serial_link.send(program, machine, args.port, args.protocol, args.resume_from,
                                   args.character_counting, on_progress=progress,
                                   operator=continue_at_cut if args.continue_at_cuts else ask_operator,
                                   log=log, control=control, checked=args.checked)
    finally:
        signal.signal(signal.SIGINT, previous)
        progress.close()
    if outcome.status != "done":
        raise WireWBError(outcome.message)
    print(outcome.message + ("" if outcome.confirmed else " (completion not confirmed by the controller)"))
    return 0
