"""Sending bend programs to machines over a serial port.

``protocol``: the sending logic as pure state machines (Grbl; line-acknowledged
and timed DIY firmwares).  ``transport``: pyserial.  ``sender``: the two
together, plus a dry run that replays the program instead of opening a port.
"""
from .protocol import Outcome, Progress
from .sender import Control, dry_run, send, send_machine
from .transport import list_ports

__all__ = ["Control", "Outcome", "Progress", "dry_run", "list_ports", "send", "send_machine"]
