"""wirewb demo: every capability, end to end, on the built-in example.

Each stage is a function (out_dir, results) -> None that writes its files
into out_dir and records what it made in results; later stages read earlier
results.  A capability joins the demo by adding its stage to STAGES.
"""
import os
import time

from ..errors import WireWBError
from ..fileio import write_json
from . import demo_stages

STAGES = demo_stages.STAGES


def add_parser(subparsers):
    parser = subparsers.add_parser("demo", help="run every pipeline on the built-in example")
    parser.add_argument("--out", default="demo-output", help="folder for the results")
    parser.set_defaults(run=run)


def run(args):
    out_dir = os.path.abspath(args.out)
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise WireWBError("--out must be a folder, and %s is a file" % out_dir)
    os.makedirs(out_dir, exist_ok=True)
    results = {}
    for name, stage in STAGES:
        start = time.perf_counter()
        print("demo: %s ..." % name, flush=True)
        stage(out_dir, results)
        print("demo: %s done in %.2f s" % (name, time.perf_counter() - start), flush=True)
    summary = os.path.join(out_dir, "demo-summary.json")
    write_json(results, summary)
    print("demo: results in %s (summary: %s)" % (out_dir, summary))
    if not results:
        raise WireWBError("demo ran no stage")
