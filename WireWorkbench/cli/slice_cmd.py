"""wirewb slice: contours and crossings of a shape file cut by planes."""
import time

from ..errors import WireWBError
from ..fileio import check_output, write_json


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "slice", help="cut a mesh or solid with planes into contours and crossings",
        description="SHAPE_FILE is OBJ, STL, OFF, PLY, STEP or FCStd.")
    add_shape_arguments(parser)
    parser.add_argument("--spacing", type=float, default=None, metavar="MM",
                        help="resample contours to this point spacing (crossings stay vertices)")
    parser.add_argument("--deflection", type=float, default=None, metavar="MM",
                        help="chordal tolerance for curved B-rep sections (default 0.05)")
    parser.add_argument("--out", required=True, help="contours JSON to write")
    parser.set_defaults(run=run)


def add_shape_arguments(parser):
    """SHAPE_FILE and --plane, as every command that slices takes them."""
    parser.add_argument("shape_file")
    parser.add_argument("--plane", action="append", default=[], metavar="PLANE",
                        help='"z=10" (or x=, y=) or "origin=X,Y,Z normal=X,Y,Z"; repeat for more planes')
    parser.add_argument("--scale", type=float, default=1.0,
                        help="scale the shape about the origin by this factor first (the planes are "
                             "placed on the scaled shape), e.g. when the scale warning says to")


def slice_to_json(shape_file, plane_texts, spacing=None, deflection=None, scale=1.0):
    """Run the slicing and return (JSON-ready dict, SliceResult)."""
    from ..cad.shapes import load_shape_file, scaled_shape
    from ..cad.slicing import slice_shape
    from ..geometry.planes import parse_plane
    planes = [parse_plane(text) for text in plane_texts]
    options = {"deflection": deflection} if deflection is not None else {}
    start = time.perf_counter()
    kind, data = load_shape_file(shape_file)
    result = slice_shape(kind, scaled_shape(kind, data, scale), planes, spacing, **options)
    data = result.structure.to_json()
    data["warnings"] = result.warnings
    data["timings"] = {"slicing": time.perf_counter() - start}
    return data, result


def run(args):
    if not args.plane:
        raise WireWBError("give at least one --plane, e.g. --plane z=10")
    check_output(args.out, [args.shape_file])
    data, _ = slice_to_json(args.shape_file, args.plane, args.spacing, args.deflection, args.scale)
    write_json(data, args.out, [args.shape_file])
    for warning in data["warnings"]:
        print("warning: %s" % warning)
    print("%d contours, %d crossings -> %s" % (len(data["contours"]), len(data["crossings"]), args.out))
