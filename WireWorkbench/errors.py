"""The one error type for what a user did wrong.

The GUI shows it in a dialog and the report view; the CLI prints its message
and exits with status 2, without a traceback.  Anything else is a bug.
"""


class WireWBError(Exception):
    """A user-facing failure: the message says what is wrong and how to fix it.

    details: an optional full report behind the message (a dialog shows it folded).
    """

    def __init__(self, message, details=""):
        super().__init__(message)
        self.details = details
