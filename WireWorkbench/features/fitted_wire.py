"""FittedWire: a wire refitted with lines and arcs a bender can make (Tune-It section 4).

Parametric on its base (edges, a wire, a sketch, a Draft wire or B-spline, a
Contour), the machine profile, the material and epsilon; it keeps the bend
program as JSON and the fit statistics of Tune-It's Table 1 as properties.
"""
import json

import FreeCAD as App

from ..cad import convert, wires
from ..errors import WireWBError
from ..profiles import list_profiles
from ..tuneit.fitting import METHODS, fit_wire
from .base import BaseProxy, add_property, attach_view_provider, is_type
from .contour import Contour


class FittedWire(BaseProxy):
    TYPE = "WireWB::FittedWire"

    def ensure_properties(self, obj):
        add_property(obj, "App::PropertyLinkSub", "Base", "Fit",
                     "The wire to fit: an object, or some of its edges")
        add_property(obj, "App::PropertyEnumeration", "Machine", "Fit", "Bending machine profile")
        add_property(obj, "App::PropertyEnumeration", "Material", "Fit", "Wire material profile")
        add_property(obj, "App::PropertyLength", "Epsilon", "Fit",
                     "Largest distance allowed between the drawing and the fitted wire", 0.6)
        add_property(obj, "App::PropertyEnumeration", "Method", "Fit",
                     "dp: exact dynamic programming; baseline: the paper's two-step labeling")
        add_property(obj, "App::PropertyInteger", "Segments", "Statistics", "", 0, read_only=True)
        add_property(obj, "App::PropertyInteger", "Lines", "Statistics", "", 0, read_only=True)
        add_property(obj, "App::PropertyInteger", "Arcs", "Statistics", "", 0, read_only=True)
        add_property(obj, "App::PropertyLength", "MaxError", "Statistics", "", 0.0, read_only=True)
        add_property(obj, "App::PropertyLength", "MeanError", "Statistics", "", 0.0, read_only=True)
        add_property(obj, "App::PropertyStringList", "SegmentKinds", "Statistics",
                     "line, arc or strike, per edge of the shape", [], read_only=True)
        add_property(obj, "App::PropertyString", "BendProgram", "Output",
                     "The bend program (JSON, wirewb-bend-program format)", "", read_only=True)
        for prop, values, default in (("Machine", list_profiles("machines"), "tuneit-desktop"),
                                      ("Material", list_profiles("materials"), "steel-3mm"),
                                      ("Method", list(METHODS), "dp")):
            if not getattr(obj, prop):
                setattr(obj, prop, values)
                setattr(obj, prop, default if default in values else values[0])

    def execute(self, obj):
        points, closed = base_polyline(obj)
        material = obj.Material
        from ..profiles import load_material
        fit = fit_wire(points, closed, machine=obj.Machine, eps=float(obj.Epsilon), method=obj.Method,
                       material=material, diameter=load_material(material).diameter_mm, name=obj.Label)
        counts = fit.counts
        obj.Segments, obj.Lines, obj.Arcs = counts["segments"], counts["lines"], counts["arcs"]
        obj.MaxError, obj.MeanError = fit.max_error, fit.mean_error
        obj.SegmentKinds = [s.method if s.kind == "arc" and s.method == "strike" else s.kind
                            for s in fit.segments]
        obj.BendProgram = json.dumps(fit.program.to_json())
        obj.Shape = wires.fitted_wire(fit.segments)
        if fit.problems:
            App.Console.PrintWarning("%s: %s\n" % (obj.Label, "; ".join(map(str, fit.problems))))


def base_polyline(obj):
    """(points, closed) of what a FittedWire fits."""
    if obj.Base is None:
        raise WireWBError("%s has no base wire: select edges, a wire, a sketch or a contour" % obj.Label)
    base, subs = obj.Base
    if is_type(base, Contour.TYPE):
        return convert.vectors_to_array(base.Points), bool(base.Closed)
    shape = base.Shape
    if subs:
        import Part
        shape = Part.Compound([base.Shape.getElement(s) for s in subs if s.startswith("Edge")])
    return wires.shape_polyline(shape, where=base.Label)


def make_fitted_wire(base, subs=(), machine=None, material=None, eps=None, method=None):
    obj = base.Document.addObject("Part::FeaturePython", "FittedWire")
    FittedWire(obj)
    obj.Base = (base, list(subs))
    for prop, value in (("Machine", machine), ("Material", material), ("Method", method)):
        if value:
            setattr(obj, prop, value)
    if eps:
        obj.Epsilon = eps
    obj.Label = "Fitted " + base.Label
    attach_view_provider(obj, "ViewProviderFittedWire")
    return obj
