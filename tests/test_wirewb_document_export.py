"""Machine programs from document objects: the export command's function and File > Export."""
import pytest

from WireWorkbench.errors import WireWBError
from test_wirewb_document_fit import stadium


@pytest.fixture
def fitted(freecad):
    from WireWorkbench.features.fitted_wire import make_fitted_wire
    doc = freecad.newDocument("WireWBExport")
    wire = make_fitted_wire(stadium(doc, freecad))
    doc.recompute()
    yield wire
    freecad.closeDocument(doc.Name)


def test_export_each_format_writes_a_file(fitted, tmp_path):
    from WireWorkbench.fabrication.exporters import FORMATS
    from WireWorkbench.features.machine_export import export_objects
    for name, (_, ext) in FORMATS.items():
        if name == "htm":   # the stock sketch cannot strike the stadium's arcs (its uninitialised sign)
            before = (tmp_path / ("wire" + ext)).read_bytes()          # the ASCII DIWire's .txt
            with pytest.raises(WireWBError, match=r"Fitted Stadium: step 1 \(bend\): 'b\d+' would make the sketch"):
                export_objects([fitted], str(tmp_path / ("wire" + ext)), name)
            assert (tmp_path / ("wire" + ext)).read_bytes() == before
            continue
        (path,) = export_objects([fitted], str(tmp_path / ("wire" + ext)), name)
        assert (tmp_path / ("wire" + ext)).stat().st_size > 0, name


def test_file_export_hook_picks_the_format_by_extension(fitted, tmp_path):
    from WireWorkbench.features.machine_export import export
    export([fitted], str(tmp_path / "wire.csv"))
    assert (tmp_path / "wire.csv").read_text().count("\n") >= 3
    with pytest.raises(WireWBError, match="cannot tell the machine format of '.txt'"):
        export([fitted], str(tmp_path / "wire.txt"))
    assert not (tmp_path / "wire.txt").exists()


def test_several_wires_go_to_one_file_each_and_bad_input_writes_nothing(fitted, tmp_path):
    from WireWorkbench.features.machine_export import export_objects
    other = fitted.Document.copyObject(fitted)
    other.Label = "Second wire"
    fitted.Document.recompute()
    paths = export_objects([fitted, other], str(tmp_path / "job.gcode"), "grbl")
    assert [p.rsplit("/", 1)[1] for p in paths] == ["job-Fitted_Stadium.gcode", "job-Second_wire.gcode"]
    with pytest.raises(WireWBError, match="select the fitted wires"):
        export_objects([], str(tmp_path / "none.gcode"), "grbl")
    box = fitted.Document.addObject("App::FeaturePython", "NotAWire")
    with pytest.raises(WireWBError, match="no bend program"):
        export_objects([fitted, box], str(tmp_path / "mixed.gcode"), "grbl")
    assert not list(tmp_path.glob("mixed*"))
