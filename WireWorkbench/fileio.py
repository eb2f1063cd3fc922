"""Files written whole or not at all: a failed step never leaves half a file behind.

Outputs are checked first: a device, FIFO or folder is never replaced, nor a
file the command reads.  Inputs are read with one message for every way a
file can be unreadable (missing, binary, nested too deep for the parser).
"""
import json
import os
import stat
import tempfile

from .errors import WireWBError
from .limits import MAX_TEXT_BYTES


def _same_file(a, b):
    if os.path.exists(a) and os.path.exists(b):
        return os.path.samefile(a, b)
    return os.path.realpath(a) == os.path.realpath(b)


def check_output(path, inputs=()):
    """Refuse an output path that is a special file, has no folder, or is one of the inputs."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise WireWBError("cannot write %s: folder %s does not exist" % (path, folder))
    if os.path.exists(path) and not stat.S_ISREG(os.stat(path).st_mode):
        raise WireWBError("cannot write %s: it is %s, not a regular file"
                          % (path, "a folder" if os.path.isdir(path) else "a device, FIFO or socket"))
    for source in inputs:
        if source and _same_file(path, source):
            raise WireWBError("cannot write %s: it is the input %s; choose another output" % (path, source))


def _temporary_copy(path, content):
    """A finished temporary file beside path holding content (str, bytes, or a function that
    writes the file at the path it is given); its name."""
    temporary = None
    try:
        handle, temporary = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(path)), prefix=".wirewb-",
                                             suffix=os.path.splitext(path)[1])
        if callable(content):
            os.close(handle)
            content(temporary)
        else:
            with os.fdopen(handle, "wb") as out:
                out.write(content.encode("utf-8") if isinstance(content, str) else content)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)   # mkstemp makes it private; a plain file is not
        return temporary
    except BaseException as exc:   # whatever stops the write, no temporary file stays
        if temporary is not None and os.path.exists(temporary):
            os.unlink(temporary)
        if isinstance(exc, OSError):
            raise WireWBError("cannot write %s: %s" % (path, exc.strerror)) from None
        raise


def write_all(contents, inputs=(), make_folders=False):
    """Write {path: str, bytes or a function writing the file at a path it is given} so that
    either every file is written or none is changed.  With ``make_folders`` the paths' missing
    folders are made, and removed again when the write fails: no new folder stays behind."""
    paths = list(contents)
    made = []
    try:
        for path in paths if make_folders else ():
            made += _missing_folders(os.path.dirname(os.path.abspath(path)))
            make_folder(os.path.dirname(os.path.abspath(path)))
        _write_all(contents, paths, inputs)
    except BaseException:
        for folder in reversed(made):   # deepest first; only ones this call made and left empty
            if os.path.isdir(folder) and not os.listdir(folder):
                os.rmdir(folder)
        raise


def _missing_folders(folder):
    """The folders from the first missing one down to ``folder`` that do not exist, outermost first."""
    missing = []
    while not os.path.isdir(folder) and os.path.dirname(folder) != folder:
        missing.insert(0, folder)
        folder = os.path.dirname(folder)
    return missing


def _write_all(contents, paths, inputs):
    for k, path in enumerate(paths):
        check_output(path, inputs)
        if any(_same_file(path, other) for other in paths[:k]):
            raise WireWBError("cannot write %s twice: give each output its own name" % path)
    temporaries = {}
    try:
        for path in paths:
            temporaries[path] = _temporary_copy(path, contents[path])
        for path in paths:   # every file is written out: only renames remain
            os.replace(temporaries[path], path)
            del temporaries[path]
    except OSError as exc:
        raise WireWBError("cannot write %s: %s" % (path, exc.strerror)) from None
    finally:
        for temporary in temporaries.values():
            os.unlink(temporary)


def write_atomically(path, content, inputs=()):
    """Write str or bytes to path through a temporary file in the same folder."""
    write_all({path: content}, inputs)


def json_text(data, path):
    """Strict JSON (no NaN or Infinity, which JSON readers refuse) for the file path."""
    try:
        return json.dumps(data, indent=1, allow_nan=False) + "\n"
    except ValueError:
        raise WireWBError("cannot write %s: a value is not a finite number (NaN or infinity)"
                          % path) from None


def write_json(data, path, inputs=()):
    write_atomically(path, json_text(data, path), inputs)


def read_text(path):
    """The whole text of a UTF-8 file, or a WireWBError saying why it cannot be read."""
    try:
        with open(path, encoding="utf-8") as handle:
            size = os.fstat(handle.fileno()).st_size
            if size > MAX_TEXT_BYTES:
                raise WireWBError("%s is %d MB, more than the %d MB a text input may have"
                                  % (path, size >> 20, MAX_TEXT_BYTES >> 20))
            return handle.read()
    except OSError as exc:
        raise WireWBError("cannot read %s: %s" % (path, exc.strerror)) from None
    except UnicodeDecodeError as exc:
        raise WireWBError("%s is not a text file (byte %d is not UTF-8)" % (path, exc.start)) from None


def read_json(path):
    """The parsed JSON of a file; malformed, binary or absurdly nested files raise WireWBError."""
    text = read_text(path)
    try:
        return json.loads(text)
    except ValueError as exc:
        raise WireWBError("%s is not valid JSON: %s" % (path, exc)) from None
    except RecursionError:
        raise WireWBError("%s is not a usable JSON file: it nests lists or objects too deeply"
                          % path) from None


def make_folder(path, probe=False):
    """Create an output folder (and its parents) or raise a WireWBError saying why not;
    probe: only find out whether it could be, before long work, and leave no folder behind."""
    created = not os.path.isdir(path)
    try:
        os.makedirs(path, exist_ok=True)
        if probe:
            os.unlink(_temporary_copy(os.path.join(path, "probe"), b""))
    except OSError as exc:
        raise WireWBError("cannot create folder %s: %s" % (path, exc.strerror)) from None
    finally:
        if probe and created and os.path.isdir(path):
            os.rmdir(path)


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
    except OSError as exc:
        raise WireWBError("cannot write %s: %s" % (path, exc.strerror)) from None
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)
