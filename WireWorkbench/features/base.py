"""What every WireWorkbench proxy shares: a type tag, no pickled state, properties added only if missing."""
import contextlib

import FreeCAD as App


class Stateless:
    """Proxies keep their data in properties: nothing of theirs goes into the file."""

    def dumps(self):
        return None

    def loads(self, state):
        return None

    # FreeCAD before 0.21 calls these instead of dumps/loads
    __getstate__ = dumps

    def __setstate__(self, state):
        return None


class BaseProxy(Stateless):
    TYPE = ""

    def __init__(self, obj):
        obj.Proxy = self
        self.ensure_properties(obj)

    def ensure_properties(self, obj):
        """Add missing properties; called on creation and on restore, so old documents still open."""

    def onDocumentRestored(self, obj):
        self.ensure_properties(obj)
        if first_feature(obj.Document) == obj:   # once per document
            report_lost_proxies(obj.Document)
        if App.GuiUp and "restore" in _gui_hooks:   # a design written headless has no view providers
            _gui_hooks["restore"](obj)


def first_feature(doc):
    """The document's first object with a WireWorkbench proxy (None when there is none)."""
    return next((o for o in doc.Objects if isinstance(getattr(o, "Proxy", None), BaseProxy)), None)


def report_lost_proxies(doc):
    """Name the objects FreeCAD restored without their code: they would silently stop recomputing.

    FreeCAD refuses to import a proxy module during restore unless it is already
    imported or lies in a Mod folder (see features/__init__.py).
    """
    lost = [o.Label for o in doc.Objects if "Proxy" in o.PropertiesList and o.Proxy is None]
    if lost:
        App.Console.PrintWarning(
            "WireWorkbench: %s opened without the code of %s (FreeCAD blocked or failed its import): "
            "they will not recompute; close it without saving, then install the workbench "
            "(make install-mod) or import WireWorkbench.features before opening it\n"
            % (doc.FileName or doc.Name, ", ".join(lost)))


def add_property(obj, kind, name, group, doc, default=None, read_only=False, hidden=False):
    if name in obj.PropertiesList:
        return
    obj.addProperty(kind, name, group, doc)
    if default is not None:
        setattr(obj, name, default)
    mode = (1 if read_only else 0) | (2 if hidden else 0)
    if mode:
        obj.setEditorMode(name, mode)


def is_type(obj, type_name):
    proxy = getattr(obj, "Proxy", None)
    return getattr(proxy, "TYPE", None) == type_name


_gui_hooks = {}   # set by gui.view_providers when it loads: features never import gui


def set_gui_hooks(attach, restore):
    """attach(obj, provider name) gives a new object its view provider; restore(obj) gives one
    to an object opened from a file that has none (the GUI layer registers both)."""
    _gui_hooks.update(attach=attach, restore=restore)


def attach_view_provider(obj, provider_name):
    """Give obj its view provider when the GUI is up (headless documents need none)."""
    if App.GuiUp and "attach" in _gui_hooks:
        _gui_hooks["attach"](obj, provider_name)


_panel_progress = []   # the callbacks of task panels running a recorded line, innermost last


@contextlib.contextmanager
def reporting_to(progress):
    """While a task panel runs its work as a recorded line of text (Gui.doCommand takes
    no objects), operations called without a progress callback report to the panel's."""
    _panel_progress.append(progress)
    try:
        yield
    finally:
        _panel_progress.pop()


def progress_or_panel(progress):
    """The caller's progress callback, else the running task panel's (None in scripts)."""
    if progress is None and _panel_progress:
        return _panel_progress[-1]
    return progress
