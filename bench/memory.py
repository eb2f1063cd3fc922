"""Peak resident memory of one piece of work, C libraries included (tracemalloc sees only
Python's allocations; HiGHS' LPs and BLAS buffers are outside it).  Measured in a fresh
interpreter, whose heap holds nothing freed by earlier work that could hide the growth."""
import os
import subprocess
import sys

FLAG = "--resident"


def resident_growth_mb(script, *args):
    """MB by which `script FLAG args` (a bench that calls ``report_growth`` when given FLAG)
    raised its resident set above where it stood before its work."""
    run = subprocess.run([sys.executable, script, FLAG, *map(str, args)], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path)))
    if run.returncode != 0:
        raise RuntimeError("%s %s %s failed:\n%s" % (script, FLAG, " ".join(map(str, args)), run.stderr[-2000:]))
    return float(run.stdout.split()[-1])


def _status_mb(field):
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024
    raise RuntimeError("no %s in /proc/self/status" % field)


def report_growth(prepare, work):
    """In the child: `prepare()` (not counted), then print how far `work(prepared)` raises the
    peak.  The peak (VmHWM) is first reset to the current resident set (clear_refs 5, Linux
    4.0 on), or imports and `prepare` would set it."""
    prepared = prepare()
    with open("/proc/self/clear_refs", "w") as clear:
        clear.write("5")
    start = _status_mb("VmRSS")
    work(prepared)
    print(_status_mb("VmHWM") - start)
