"""What every WireWorkbench proxy shares: a type tag, no pickled state, properties added only if missing."""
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


_view_provider_factory = []   # set by gui.view_providers when it loads: features never import gui


def set_view_provider_factory(factory):
    """factory(obj, provider name) gives obj its view provider (the GUI layer registers it)."""
    _view_provider_factory[:] = [factory]


def attach_view_provider(obj, provider_name):
    """Give obj its view provider when the GUI is up (headless documents need none)."""
    if App.GuiUp and _view_provider_factory:
        _view_provider_factory[0](obj, provider_name)
