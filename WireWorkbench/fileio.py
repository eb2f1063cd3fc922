"""Files written whole or not at all: a failed step never leaves half a file behind."""
import json
import os
import tempfile

from .errors import WireWBError


def write_atomically(path, content):
    """Write str or bytes to path through a temporary file in the same folder."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise WireWBError("cannot write %s: folder %s does not exist" % (path, folder))
    handle, temporary = tempfile.mkstemp(dir=folder, prefix=".wirewb-")
    try:
        with os.fdopen(handle, "wb") as out:
            out.write(content.encode("utf-8") if isinstance(content, str) else content)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)   # mkstemp makes it private; a plain file is not
        os.replace(temporary, path)
    except OSError as exc:
        raise WireWBError("cannot write %s: %s" % (path, exc.strerror)) from None
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)


def write_json(data, path):
    write_atomically(path, json.dumps(data, indent=1) + "\n")


def save_document(doc, path):
    """Save a FreeCAD document under a new name in path's folder, then rename it to path:
    no half-written file, no FreeCAD backup copies."""
    handle, temporary = tempfile.mkstemp(suffix=".FCStd", prefix=".wirewb-",
                                         dir=os.path.dirname(os.path.abspath(path)))
    os.close(handle)
    os.unlink(temporary)
    try:
        doc.saveAs(temporary)
        os.replace(temporary, os.path.abspath(path))
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)
