import json

from accuracy import METHODS
from accuracy.cli import main


def test_methods_table(capsys):
    assert main(["methods"]) == 0
    out = capsys.readouterr().out
    for name in METHODS:
        assert name in out
    row = next(line for line in out.splitlines() if line.startswith("demoivre "))
    assert row.split()[1:6] == ["6.0", "3.0", "0.0", "0.0", "0.0"]


def test_methods_json(capsys):
    assert main(["methods", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {r["method"] for r in rows} == set(METHODS)
    assert all({"mul", "add", "div", "sqrt", "trig", "growth", "source"} <= set(r) for r in rows)


def test_shade_json_with_truth(capsys):
    argv = ["shade", "--method", "demoivre", "--na", "0,0,1", "--nb", "1,0,0", "--light", "0,0.6,0.8",
            "--k", "8", "--dtype", "float32", "--truth", "--json"]
    assert main(argv) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["n"] == list(range(9)) and len(rec["intensity"]) == 9
    # theta = 90 degrees, Ia = 0.8, It = L.x = 0: I(n) = 0.8 cos(n pi/16)
    import math
    for n, v in enumerate(rec["truth"]):
        assert abs(v - 0.8 * math.cos(n * math.pi / 16)) < 1e-7
    assert max(rec["abs_error"]) < 1e-6 and rec["truth_precision_bits"] == 128


def test_shade_table(capsys):
    assert main(["shade", "--method", "slerp", "--na", "0,0,1", "--nb", "1,0,0", "--light", "0,0.6,0.8",
                 "--k", "4", "--backend", "numpy", "--truth"]) == 0
    out = capsys.readouterr().out
    assert "slerp, float32, numpy arithmetic" in out and "ulps" in out


def test_shade_bad_input_exits_2(capsys):
    assert main(["shade", "--method", "demoivre", "--na", "0,0,1", "--nb", "0,0,-1", "--light", "0,0.6,0.8",
                 "--k", "8"]) == 2
    assert "opposite normals" in capsys.readouterr().err
    assert main(["shade", "--method", "demoivre", "--na", "0,0,1", "--nb", "1,0,0", "--light", "0,0.6,0.8",
                 "--k", "0"]) == 2
    assert "k: must be an integer >= 1" in capsys.readouterr().err
