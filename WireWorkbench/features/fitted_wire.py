"""FittedWire: a wire refitted with lines and arcs a bender can make (Tune-It section 4).

Parametric on its base (edges, a wire, a sketch, a Draft wire or B-spline, a
Contour), the machine profile, the material and epsilon; it keeps the bend
program as JSON and the fit statistics of Tune-It's Table 1 as properties.
"""
import hashlib
import json

import FreeCAD as App
import numpy as np

from ..cad import convert, wires
from ..errors import WireWBError
from ..profiles import list_profiles
from ..tuneit.fitting import METHODS, fit_pieces, fit_wire, split_at_corners
from .base import BaseProxy, add_property, attach_view_provider, is_type
from .contour import Contour


PREPARED = {}     # fit inputs -> FitResult fitted ahead with progress (prepare_fits)


def fit_key(points, closed, machine, eps, method, material):
    digest = hashlib.sha1(np.ascontiguousarray(points, dtype=float).tobytes()).hexdigest()
    return digest, bool(closed), machine, round(float(eps), 9), method, material


def prepare_fits(base, subs, machine, material, eps, method, progress=None):
    """Fit what a FittedWire of (base, subs) would, before it exists, as the
    task panel does (with progress and Stop, a failure reported without a
    failed recompute): [(piece index, or -1 for the whole wire, FitResult)].
    The results wait in PREPARED for the executes of the objects made next."""
    from ..profiles import load_material
    points, closed = polyline_of(base, subs)
    fitted, corners = fit_pieces(points, closed, machine, eps, method=method, material=material,
                                 diameter=load_material(material).diameter_mm, name=base.Label,
                                 progress=progress)
    made = []
    for index, (piece, fit) in enumerate(fitted):
        PREPARED[fit_key(piece.points, piece.closed, machine, eps, method, material)] = fit
        made.append((index if corners else -1, fit))
    return made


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
        add_property(obj, "App::PropertyInteger", "Piece", "Fit",
                     "-1: the whole wire; k: its piece k when split at the corners the machine "
                     "cannot bend (numbered from 0 along the wire)", -1)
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
        eps = float(obj.Epsilon)
        if obj.Piece >= 0:
            pieces, _ = split_at_corners(points, closed, obj.Machine, eps)
            if obj.Piece >= len(pieces):
                raise WireWBError("%s: the base wire has %d pieces between corners the machine cannot "
                                  "bend; piece %d does not exist" % (obj.Label, len(pieces), obj.Piece))
            points, closed = pieces[obj.Piece].points, pieces[obj.Piece].closed
        material = obj.Material
        fit = PREPARED.pop(fit_key(points, closed, obj.Machine, eps, obj.Method, material), None)
        if fit is None:
            from ..profiles import load_material
            fit = fit_wire(points, closed, machine=obj.Machine, eps=eps, method=obj.Method,
                           material=material, diameter=load_material(material).diameter_mm,
                           name=obj.Label, progress=recompute_progress(obj.Label))
        counts = fit.counts
        obj.Segments, obj.Lines, obj.Arcs = counts["segments"], counts["lines"], counts["arcs"]
        obj.MaxError, obj.MeanError = fit.max_error, fit.mean_error
        obj.SegmentKinds = [s.method if s.kind == "arc" and s.method == "strike" else s.kind
                            for s in fit.segments]
        obj.BendProgram = json.dumps(fit.program.to_json())
        obj.Shape = wires.fitted_wire(fit.segments)
        if fit.problems:
            App.Console.PrintWarning("%s: %s\n" % (obj.Label, "; ".join(map(str, fit.problems))))


def recompute_progress(label):
    """Progress of a fit a recompute runs: its percentage in the status bar
    of the GUI, repainted without taking user input (no Stop: a recompute
    cannot be abandoned halfway; the task panel fits with Stop before it)."""
    if not App.GuiUp:
        return None
    import FreeCADGui as Gui
    from PySide import QtCore, QtGui
    bar = Gui.getMainWindow().statusBar()

    def show(fraction):
        bar.showMessage("Fitting %s: %d %%" % (label, round(100 * fraction)))
        QtGui.QApplication.processEvents(QtCore.QEventLoop.ExcludeUserInputEvents)
    return show


def base_polyline(obj):
    """(points, closed) of what a FittedWire fits."""
    if obj.Base is None:
        raise WireWBError("%s has no base wire: select edges, a wire, a sketch or a contour" % obj.Label)
    return polyline_of(*obj.Base)


def polyline_of(base, subs):
    """(points, closed) of an object, or of some of its edges."""
    if is_type(base, Contour.TYPE):
        return convert.vectors_to_array(base.Points), bool(base.Closed)
    shape = base.Shape
    if subs:
        import Part
        shape = Part.Compound([base.Shape.getElement(s) for s in subs if s.startswith("Edge")])
    return wires.shape_polyline(shape, where=base.Label)


def make_fitted_wire(base, subs=(), machine=None, material=None, eps=None, method=None, piece=-1):
    obj = base.Document.addObject("Part::FeaturePython", "FittedWire")
    FittedWire(obj)
    obj.Base = (base, list(subs))
    for prop, value in (("Machine", machine), ("Material", material), ("Method", method)):
        if value:
            setattr(obj, prop, value)
    if eps:
        obj.Epsilon = eps
    obj.Piece = piece
    obj.Label = "Fitted " + base.Label + ("" if piece < 0 else " piece %d" % (piece + 1))
    attach_view_provider(obj, "ViewProviderFittedWire")
    return obj
