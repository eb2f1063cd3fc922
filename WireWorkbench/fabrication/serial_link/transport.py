"""The pyserial side: open a port (or a pyserial URL), read lines, write bytes, list ports.

Every way a port fails to open becomes a WireWBError that says what to do;
failures once open (SerialException, EIO on an unplugged USB adapter) are
raised as LinkLost for the sender to turn into a resumable fault.
"""
import errno
import time

from ...errors import WireWBError

try:   # pyserial's flush (tcdrain) raises termios.error, not OSError, when the link drops
    from termios import error as _TermiosError
except ImportError:   # Windows
    _TermiosError = OSError


class LinkLost(Exception):
    """The port went away or failed while the job ran."""


def list_ports():
    """(device, description, hardware id) of each serial port the system reports."""
    from serial.tools import list_ports as tools
    return [(port.device, port.description, port.hwid) for port in sorted(tools.comports())]


def _ports_hint():
    found = [device for device, _, _ in list_ports()]
    return "ports found: %s" % (", ".join(found) if found else "none") + " (wirewb send --list-ports)"


class SerialTransport:
    def __init__(self, port, baudrate, read_timeout=0.02):
        import serial
        self._serial_module = serial
        self.port = port
        try:
            self.link = serial.serial_for_url(port, baudrate=baudrate, timeout=read_timeout,
                                              write_timeout=2.0, exclusive=True)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise WireWBError(self._open_error(port, exc)) from None
        self._buffer = bytearray()

    @staticmethod
    def _open_error(port, exc):
        text = str(exc)
        number = getattr(exc, "errno", None)
        if number == errno.ENOENT or "No such file" in text:
            return "serial port %s does not exist; %s" % (port, _ports_hint())
        if number in (errno.EBUSY, errno.EAGAIN) or "exclusively lock" in text or "busy" in text.lower():
            return ("serial port %s is busy: another program (a serial monitor, another sender) has it "
                    "open; close it and retry" % port)
        if number == errno.EACCES or "Permission denied" in text:
            return ("no permission to open %s: add yourself to the 'dialout' group (then log in again)"
                    % port)
        return "cannot open serial port %s: %s" % (port, text)

    def write(self, data):
        if not data:
            return
        try:
            self.link.write(data)
            self.link.flush()
        except (self._serial_module.SerialException, OSError, _TermiosError) as exc:
            raise LinkLost(str(exc)) from None

    def reset_board(self):
        """Pulse DTR low: an Arduino's auto-reset capacitor restarts the board, as opening the port
        does.  Returns False where the port has no DTR line (a pseudo-terminal, some adapters)."""
        try:
            self.link.dtr = False
            time.sleep(0.05)
            self.link.dtr = True
        except (self._serial_module.SerialException, OSError, _TermiosError):
            return False
        self._buffer.clear()
        return True

    def flush_input(self):
        """Drop what the board printed so far (its boot output), received or still buffered."""
        try:
            self.link.reset_input_buffer()
        except (self._serial_module.SerialException, OSError, _TermiosError) as exc:
            raise LinkLost(str(exc)) from None
        self._buffer.clear()

    def read_lines(self):
        """The complete lines received so far (waits up to the read timeout for the first byte)."""
        try:
            chunk = self.link.read(self.link.in_waiting or 1)
        except (self._serial_module.SerialException, OSError, _TermiosError) as exc:
            raise LinkLost(str(exc)) from None
        self._buffer += chunk
        lines = []
        while b"\n" in self._buffer:
            raw, _, rest = self._buffer.partition(b"\n")
            self._buffer = bytearray(rest)
            lines.append(raw.decode("ascii", errors="replace").strip("\r"))
        return lines

    def close(self):
        try:
            self.link.close()
        except (self._serial_module.SerialException, OSError, _TermiosError):
            pass
