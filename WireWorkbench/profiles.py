"""Machine and material profiles: data files, validated on load.

Built-in profiles live in resources/profiles/{machines,materials}/NAME.json.
A user adds their own by dropping a JSON file in the folder named by the
environment variable WIREWB_PROFILES (subfolders machines/ and materials/)
or in ~/.wirewb/profiles; those shadow the built-in ones of the same name.
Keys a module of its own needs (an exporter's axis letters, say) sit in the
same file and are validated by that module (the arcs' springback calibrations,
"arc_springback", by fabrication/arc_springback.py).
"""
import os
from dataclasses import dataclass, field

from . import RESOURCES
from .errors import WireWBError
from .fileio import read_json

BUILTIN = os.path.join(RESOURCES, "profiles")


def search_path():
    paths = []
    if os.environ.get("WIREWB_PROFILES"):
        paths.append(os.environ["WIREWB_PROFILES"])
    paths.append(os.path.join(os.path.expanduser("~"), ".wirewb", "profiles"))
    paths.append(BUILTIN)
    return paths


@dataclass(frozen=True)
class Material:
    name: str
    diameter_mm: float
    bending_stiffness_Nm2: float
    max_torque_Nm: float
    friction: float
    density_kg_m3: float
    description: str = ""


@dataclass(frozen=True)
class Machine:
    name: str
    dimensions: int           # 2: planar bends only; 3: also rotates the wire
    min_feed_mm: float        # shortest straight feed between bends (L_min)
    min_radius_mm: float      # tightest interpolated arc (R_min); tighter: strike bending
    strike_increment_mm: float  # feed between strikes of a strike-bent arc (L_in)
    max_bend_deg: float       # largest single bend (alpha_max)
    springback: dict = field(default_factory=lambda: {"scale": 1.0, "offset_deg": 0.0})
    description: str = ""
    extra: dict = field(default_factory=dict)  # exporter- or simulator-specific keys


_REQUIRED = {
    "materials": {"diameter_mm": float, "bending_stiffness_Nm2": float, "max_torque_Nm": float,
                  "friction": float, "density_kg_m3": float},
    "machines": {"dimensions": int, "min_feed_mm": float, "min_radius_mm": float,
                 "strike_increment_mm": float, "max_bend_deg": float},
}


def list_profiles(kind):
    names = set()
    for base in search_path():
        folder = os.path.join(base, kind)
        if os.path.isdir(folder):
            names.update(f[:-5] for f in os.listdir(folder) if f.endswith(".json"))
    return sorted(names)


def _find(kind, name):
    if os.path.isfile(name):
        return name
    for base in search_path():
        candidate = os.path.join(base, kind, name + ".json")
        if os.path.isfile(candidate):
            return candidate
    raise WireWBError("unknown %s profile '%s'; known: %s (add NAME.json under %s)"
                      % (kind[:-1], name, ", ".join(list_profiles(kind)),
                         os.path.join(search_path()[0], kind)))


def _load(kind, name):
    path = _find(kind, name)
    try:
        data = read_json(path)
    except WireWBError as exc:
        raise WireWBError("cannot read %s profile: %s" % (kind[:-1], exc)) from None
    if not isinstance(data, dict):
        raise WireWBError("%s profile %s must hold a JSON object" % (kind[:-1], path))
    for key, kind_type in _REQUIRED[kind].items():
        value = data.get(key)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (value >= 0) \
                or value == float("inf"):
            raise WireWBError("%s profile %s: '%s' must be a non-negative number"
                              % (kind[:-1], path, key))
        data[key] = kind_type(value)
    data.setdefault("name", os.path.basename(path)[:-5])
    return data


def profile_data(kind, name):
    """The validated JSON object of a profile ("machines" or "materials"), e.g. to copy it."""
    return _load(kind, name)


def user_folder(kind):
    """Where a user's own profiles of this kind go (the first folder of the search path)."""
    return os.path.join(search_path()[0], kind)


def load_material(name):
    data = _load("materials", name)
    if data["diameter_mm"] <= 0 or data["bending_stiffness_Nm2"] <= 0:
        raise WireWBError("material profile '%s': diameter and stiffness must be positive" % name)
    fields = {k: data[k] for k in Material.__dataclass_fields__ if k in data}
    return Material(**fields)


def load_machine(name):
    data = _load("machines", name)
    if data["dimensions"] not in (2, 3):
        raise WireWBError("machine profile '%s': dimensions must be 2 or 3" % name)
    if not 0 < data["max_bend_deg"] <= 180:
        raise WireWBError("machine profile '%s': max_bend_deg must be in (0, 180], got %g"
                          % (name, data["max_bend_deg"]))
    if data["strike_increment_mm"] <= 0:
        raise WireWBError("machine profile '%s': strike_increment_mm must be positive" % name)
    if not isinstance(data.get("springback", {}), dict):   # its numbers: single_bend.springback
        raise WireWBError("machine profile '%s': springback must be an object such as "
                          "{\"scale\": 1.05, \"offset_deg\": 1.0}" % name)
    known = set(Machine.__dataclass_fields__) - {"extra"}
    fields = {k: data[k] for k in known if k in data}
    return Machine(extra={k: v for k, v in data.items() if k not in known}, **fields)
