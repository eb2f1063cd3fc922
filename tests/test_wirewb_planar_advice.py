"""What the layering says when no pair stands: it claims too few crossings only when no pair of
contours shares two (the torus of test_wirewb_planar_cli), not when pairs do (the bunny)."""
import collections
import json

from test_wirewb_planar_cli import main, planar_arguments


def test_no_pair_advice_names_the_contours_left_when_pairs_share_two_crossings(freecad, tmp_path):
    out = tmp_path / "bunny"
    assert main(planar_arguments("bunny_8k.obj", 4) + ["--out", str(out)]) == 1    # no stable order
    report = json.loads((out / "report.json").read_text())
    assert not report["stable"] and report["partial_order"] == []
    per_pair = collections.Counter(tuple(sorted(c["contours"])) for c in report["crossings"])
    assert max(per_pair.values()) >= 2                    # some pairs do cross twice
    assert not any("a pair needs two crossings" in line for line in report["advice"])
    line, = [line for line in report["advice"] if "form a stable pair" in line]
    left = [int(i) for i in line.split("(", 1)[1].split(")", 1)[0].split(", ")]
    assert sorted(left + [int(a.split()[1]) for a in report["advice"] if "cannot be held" in a]) == \
        sorted(report["blocking_wires"])                 # the held ones and the unheld ones: all
    if line.endswith("no two of them share two usable crossings"):   # checked on the crossings
        assert all(count < 2 for pair, count in per_pair.items() if set(pair) <= set(left))
