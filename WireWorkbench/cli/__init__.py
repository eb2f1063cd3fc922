"""./wirewb: the pipelines for scripts and CI.

Each subcommand lives in its own module here with ``add_parser(subparsers)``
and ``run(args)``; ``main`` turns a WireWBError into one line and exit 2.
"""
import importlib
import sys

from ..errors import WireWBError
from .arguments import OneLineParser

SUBCOMMANDS = ("slice", "demo", "fit", "planar", "export", "send", "calibrate", "instructions", "tune")


def build_parser():
    parser = OneLineParser(prog="wirewb", description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name in SUBCOMMANDS:
        module = importlib.import_module("%s.%s_cmd" % (__name__, name))
        module.add_parser(subparsers)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args) or 0
    except WireWBError as exc:
        print("wirewb %s: error: %s" % (args.command, exc), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("wirewb %s: cancelled" % args.command, file=sys.stderr)
        return 130
