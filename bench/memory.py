"""Peak resident memory of one piece of work, C libraries included (tracemalloc sees only
Python's allocations; HiGHS' LPs and BLAS buffers are outside it).  Measured in a fresh
interpreter, whose heap holds nothing freed by earlier work that could hide the growth."""
import os
import resource
import subprocess
import sys

FLAG = "--resident"


def _resident_mb():
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def resident_growth_mb(script, *args):
    """MB by which `script FLAG args` (a bench that calls ``report_growth`` when given FLAG)
    raised its resident set above where it stood before its work."""
    run = subprocess.run([sys.executable, script, FLAG, *map(str, args)], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path)))
    try:
        return float(run.stdout.split()[-1])
    except (IndexError, ValueError):
        return float("nan")


def report_growth(prepare, work):
    """In the child: `prepare()` (not counted), then print how far `work(prepared)` raises the peak."""
    prepared = prepare()
    start = _resident_mb()
    work(prepared)
    print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - start)
