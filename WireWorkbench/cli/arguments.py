"""Argument types and the parser of every subcommand: numbers checked when parsed, one-line errors."""
import argparse
import math


class OneLineParser(argparse.ArgumentParser):
    """Usage errors in one line, as every other failure of the CLI (exit 2)."""

    def error(self, message):
        self.exit(2, "%s: error: %s (see %s --help)\n" % (self.prog, message, self.prog))


def _number(text, accept, what):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError("expected a number, got '%s'" % text) from None
    if not (math.isfinite(value) and accept(value)):
        raise argparse.ArgumentTypeError("expected %s, got '%s'" % (what, text))
    return value


def positive_number(text):
    return _number(text, lambda v: v > 0, "a positive finite number")


def non_negative_number(text):
    return _number(text, lambda v: v >= 0, "a finite number, zero or more")
