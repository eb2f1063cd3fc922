"""Shared fixtures: the project on sys.path, FreeCAD when installed, the shared data."""
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)
import WireWorkbench  # noqa: E402,F401  (it puts .deps/, the packages Debian lacks, on the path)

SHARED_DATA = os.environ.get("WIREWB_SHARED_DATA",
                             os.path.join(os.path.dirname(ROOT), "shared", "data"))


def shared_path(*parts):
    """Path to a file of ../shared/data, or skip the test when the folder is absent."""
    path = os.path.join(SHARED_DATA, *parts)
    if not os.path.exists(path):
        pytest.skip("shared data not available: %s (CI has ../shared/data)" % path)
    return path


def pytest_configure(config):
    # llvmlite's own, when numba loads on Python 3.11
    config.addinivalue_line("filterwarnings", "ignore:path is deprecated:DeprecationWarning")


@pytest.fixture(autouse=True)
def send_journal(tmp_path, monkeypatch):
    """Each test keeps its own record of unfinished sends (never the user's ~/.wirewb/state)."""
    folder = tmp_path / "send-journal"
    monkeypatch.setenv("WIREWB_STATE", str(folder))
    return folder


@pytest.fixture(scope="session")
def freecad():
    from WireWorkbench.cad.freecad_env import import_freecad
    from WireWorkbench.errors import WireWBError
    try:
        return import_freecad()
    except WireWBError as exc:
        pytest.skip(str(exc))


@pytest.fixture
def document(freecad):
    """A new document holding the built-in example mesh, with undo on; closed afterwards."""
    import Mesh
    doc = freecad.newDocument("WireWBTest")
    doc.UndoMode = 1
    mesh = doc.addObject("Mesh::Feature", "Blob")
    mesh.Mesh = Mesh.Mesh(os.path.join(ROOT, "examples", "blob.obj"))
    doc.recompute()
    name = doc.Name
    yield doc, mesh
    if name in freecad.listDocuments():
        freecad.closeDocument(name)


def _hypothesis_profiles():
    """CI runs the property tests on a fixed sequence of examples, so a red run can be replayed."""
    from hypothesis import settings
    settings.register_profile("ci", derandomize=True, database=None)
    if os.environ.get("CI"):
        settings.load_profile("ci")


_hypothesis_profiles()
