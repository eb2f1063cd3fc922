"""What the last send of a program to a machine left behind, so that a resume neither repeats
nor skips a step without the operator saying so.

After a fault or an abort, ``record`` keeps the last step the controller confirmed and the
steps it may have made without confirming them (lines in flight, lines accepted but not
synced).  ``check_resume`` then refuses a start step that would repeat a confirmed step,
skip a step never sent, or bet on an uncertain step, unless the operator has looked at the
wire and says so (``checked``).  A send that completes clears the record.

The records are small JSON files in $WIREWB_STATE, or ~/.wirewb/state, one per program
content and machine.
"""
import hashlib
import json
import os
import time

from ...errors import WireWBError


def _folder():
    return os.environ.get("WIREWB_STATE") or os.path.join(os.path.expanduser("~"), ".wirewb", "state")


def _path(program, machine_name):
    content = json.dumps(program.to_json(), sort_keys=True) + "\0" + machine_name
    return os.path.join(_folder(), "send-%s.json" % hashlib.sha256(content.encode()).hexdigest()[:20])


def load(program, machine_name):
    """The record of the last unfinished send, or None."""
    try:
        with open(_path(program, machine_name)) as handle:
            record = json.load(handle)
        return {"last_step": int(record["last_step"]), "uncertain": [int(s) for s in record["uncertain"]],
                "when": str(record["when"]), "message": str(record["message"])}
    except (OSError, ValueError, KeyError, TypeError):
        return None            # no record, or one this version cannot read: nothing to hold against


def record(program, machine_name, outcome):
    """Keep what a send that did not complete leaves for the resume; clear it once done."""
    path = _path(program, machine_name)
    if outcome.status == "done" or outcome.resume_from is None:
        if os.path.exists(path):
            os.remove(path)
        return
    os.makedirs(os.path.dirname(path), exist_ok=True)
    data = {"last_step": outcome.last_step, "uncertain": list(outcome.uncertain_steps),
            "when": time.strftime("%Y-%m-%d %H:%M:%S"), "message": outcome.message}
    temporary = path + ".tmp"
    with open(temporary, "w") as handle:
        json.dump(data, handle)
    os.replace(temporary, path)


def check_resume(program, machine_name, start_step, checked):
    """Raise WireWBError when ``start_step`` would repeat, skip or guess at a step of the last send."""
    if start_step == 0 or checked:
        return             # a new wire from the start, or the operator has looked at the machine
    last = load(program, machine_name)
    if last is None:
        return
    made, uncertain = last["last_step"], last["uncertain"]
    where = "the send of this program to '%s' that stopped at %s" % (machine_name, last["when"])
    if uncertain:
        raise WireWBError(
            "%s left step%s %s uncertain (sent, but not confirmed made): look at the wire, then resume "
            "with --resume-from STEP --checked, STEP being the first step the machine did not make "
            "(%d to %d)" % (where, "s" if len(uncertain) > 1 else "", ", ".join(map(str, uncertain)),
                           uncertain[0], uncertain[-1] + 1))
    if start_step <= made:
        raise WireWBError("%s confirmed steps up to %d as made: starting at step %d would make steps %d to %d "
                          "twice; resume with --resume-from %d (or add --checked to repeat them on purpose)"
                          % (where, made, start_step, start_step, made, made + 1))
    if start_step > made + 1:
        raise WireWBError("%s made steps up to %d: starting at step %d would skip steps %d to %d; resume with "
                          "--resume-from %d (or add --checked to skip them on purpose)"
                          % (where, made, start_step, made + 1, start_step - 1, made + 1))
