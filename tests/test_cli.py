import json

import numpy as np
import pytest

from accuracy import DTYPES, METHODS, demo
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


README_SHADE = ["shade", "--method", "demoivre", "--na", "0,0,1", "--nb", "1,0,0", "--light", "0,0.6,0.8",
                "--k", "8", "--dtype", "float32", "--truth"]


def test_shade_truth_headline_is_err_u_not_exploding_ulps(capsys):
    # issue 9: at n = 8 the truth is 0 and the error 8.2e-8 = 1.38 u, which the ordinal ulp
    # count reported as 867,165,512
    assert main(README_SHADE) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    header = lines[1].split()
    assert header == ["n", "intensity", "truth", "abs_error", "err_u", "grey", "ulps"]
    row8 = dict(zip(header, next(line for line in lines if line.startswith("8 ")).split()))
    assert 1.0 < float(row8["err_u"]) < 2.0 and float(row8["grey"]) < 1e-4
    assert row8["ulps"] == "-" and "867165512" not in out
    assert "|truth| >= 0.0625" in out and "err_u = abs_error / u, u = 2^-24" in out
    row3 = dict(zip(header, next(line for line in lines if line.startswith("3 ")).split()))
    assert row3["ulps"] == "1"                                   # far from zero: shown

    assert main(README_SHADE + ["--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["ulps"][8] is None and rec["ulps"][3] == 1 and rec["ulps_floor"] == 1 / 16
    assert rec["unit_roundoff"] == 2.0 ** -24
    assert rec["err_u"][8] == rec["abs_error"][8] * 2 ** 24 and 1.0 < rec["err_u"][8] < 2.0
    assert rec["grey"][8] == 255 * rec["abs_error"][8]


SHADE = ["shade", "--method", "slerp", "--na", "0,0,1", "--nb", "1,0,0", "--light", "0,0.6,0.8", "--k", "4"]


def test_shininess_without_view_is_an_error(capsys):
    assert main(SHADE + ["--shininess", "8"]) == 2
    err = capsys.readouterr().err
    assert "--shininess" in err and "--view" in err


def test_view_without_shininess_uses_the_printed_default(capsys):
    from accuracy import shade
    from accuracy.cli import SHININESS_DEFAULT

    assert main(SHADE + ["--view", "0,0,1", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["shininess"] == SHININESS_DEFAULT == 32.0 and rec["shininess_default"] is True
    assert rec["view"] == [0.0, 0.0, 1.0]
    want = shade("slerp", [0, 0, 1], [1, 0, 0], [0, 0.6, 0.8], 4, view=[0, 0, 1], shininess=32.0)
    assert rec["intensity"] == [float(v) for v in want]
    assert main(SHADE + ["--view", "0,0,1"]) == 0
    assert "shininess 32 (the default" in capsys.readouterr().out.splitlines()[0]
    assert main(SHADE + ["--view", "0,0,1", "--shininess", "8"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert "shininess 8" in first and "default" not in first
    with pytest.raises(SystemExit):
        main(["shade", "--help"])
    assert "(default 32, printed in the output header and JSON)" in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize("backend", ["jax", "numpy"])
def test_shade_truth_with_eps_follows_the_branch_taken(capsys, backend):
    # Nb 1e-3 from Na: float32's acos setup computes theta = 9.77e-4 < eps = 9.9e-4 < 1e-3,
    # so the method falls back; truth on the exact angle would not (error 9.1e-4)
    argv = ["shade", "--method", "demoivre", "--na", "0,0,1", "--nb", "0.0009999998333,0,0.9999995",
            "--light", "0.9,0.1,0.4", "--k", "16", "--eps", "9.9e-4", "--backend", backend,
            "--truth", "--json"]
    assert main(argv) == 0
    rec = json.loads(capsys.readouterr().out)
    assert max(rec["err_u"]) <= 8           # a dot product's rounding, not the other branch


def test_demo_headline_is_err_u_and_its_ulps_stay_tied_to_it(capsys):
    # far from zero (|value|, |truth| in [1/16, 1], one sign) one ulp is at least u/8, so a
    # sample's ulps are at most 8 err/u: an ulp count past that would be a zero crossing or a
    # near-zero truth leaking into the table (bfloat16 slerp printed 30,870 at 16.8 u)
    # (five methods: the table's arithmetic is the same for each; every method x format x
    # arithmetic is shaded elsewhere, tests/test_analysis.py; the demo's default is all of them)
    picked = ("demoivre", "slerp", "phong", "gouraud", "chebyshev")
    assert demo.selection() == (tuple(METHODS), tuple(DTYPES))
    assert main(["demo", "--k", "16", "--scanlines", "6", "--seed", "3", "--methods", ",".join(picked)]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines() if not line.startswith("#")]
    head, body = rows[0], [r for r in rows[1:] if len(r) == 8]
    assert head[:5] == ["method", "dtype", "arith", "err/u", "grey"]
    assert len(body) == len(picked) * 4 * 2 and {r[0] for r in body} == set(picked)
    for method, dtype, arith, err_u, grey, max_abs, ulps, *_ in ([*r[:7]] for r in body):
        if ulps != "-":
            # err/u is printed to one decimal: the true value is within 0.05 of it
            assert float(ulps) <= 8 * (float(err_u) + 0.05), (method, dtype, arith)
        assert float(grey) == pytest.approx(255 * float(max_abs), rel=1e-2)


def test_demo_refuses_an_unknown_method_or_format(capsys):
    assert main(["demo", "--methods", "demoivre,frobnicate"]) != 0
    assert "methods: unknown 'frobnicate'" in capsys.readouterr().err
    assert main(["demo", "--dtypes", "float8"]) != 0
    assert "dtypes: unknown 'float8'" in capsys.readouterr().err
    assert main(["demo", "--methods", ""]) != 0          # an empty selection is refused, not dropped
    assert "methods: empty selection" in capsys.readouterr().err
    assert demo.selection("phong, gouraud,phong", "float16") == (("phong", "gouraud"), ("float16",))


def test_shade_bound_prints_a_bound_above_the_error(capsys):
    argv = ["shade", "--method", "demoivre", "--na", "0,0,1", "--nb", "1,0,0", "--light", "0,0.6,0.8",
            "--k", "8", "--truth", "--bound", "--json"]
    assert main(argv) == 0
    rec = json.loads(capsys.readouterr().out)
    assert len(rec["bound"]) == 9
    assert all(e <= b for e, b in zip(rec["abs_error"], rec["bound"]))
    with pytest.raises(SystemExit):
        main(["shade", "--method", "demoivre", "--na", "0,0,1", "--nb", "1,0,0", "--light", "0,0.6,0.8",
              "--k", "8", "--bound", "--view", "0,0,1", "--frobnicate"])
    # the specular term's bound (the Blinn power analysed too), above its error, its power named
    assert main(argv + ["--view", "0.3,0.2,0.93", "--shininess", "16"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["shininess"] == 16 and len(rec["bound"]) == 9
    assert all(e <= b for e, b in zip(rec["abs_error"], rec["bound"])) and max(rec["bound"]) > 0
    assert "the specular power max(0, H.N)^shininess" in rec["bound_sources"]["shares"]


def test_shade_takes_a_family_name_and_refuses_a_bad_parameter_by_name(capsys):
    # issue 13: angular:N is a method name; the command line took only the registry's keys
    argv = ["shade", "--method", "angular:32", "--na", "0,0,1", "--nb", "1,0,0", "--light", "0,0.6,0.8",
            "--k", "4", "--json"]
    assert main(argv) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["method"] == "angular:32" and len(rec["intensity"]) == 5
    for bad in ("angular:1", "angular:x", "nope"):
        with pytest.raises(SystemExit) as exc:
            main(argv[:2] + [bad] + argv[3:])
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert "--method" in err and (("angular:N needs an integer N >= 2" in err) if ":" in bad
                                      else "unknown method 'nope'" in err and "angular:N" in err)


def test_shade_takes_vectors_that_start_with_a_minus(capsys):
    # argparse reads "-3,-6,-9" after --nb as an option of its own; the CLI joins it
    assert main(["shade", "--method", "slerp", "--na", "-1,0,0", "--nb", "0,-1,0", "--light", "-.6,0,-.8",
                 "--k", "2", "--dtype", "float64", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    want = main(["shade", "--method", "slerp", "--na=-1,0,0", "--nb=0,-1,0", "--light=-.6,0,-.8",
                 "--k", "2", "--dtype", "float64", "--json"])
    assert want == 0 and json.loads(capsys.readouterr().out) == rec
    np.testing.assert_allclose(rec["intensity"], [0.6, 0.6 / np.sqrt(2), 0.0], atol=1e-15)
    # and what it then finds is refused by name: (1, 2, 3) against -3 (1, 2, 3)
    assert main(["shade", "--method", "slerp", "--na", "1,2,3", "--nb", "-3,-6,-9", "--light", "0,0.6,0.8",
                 "--k", "4"]) == 2
    assert "na, nb: opposite normals" in capsys.readouterr().err


def test_sweep_and_reproduce_refuse_bad_arguments_by_name(capsys, tmp_path):
    assert main(["sweep", "drift", "--out", str(tmp_path), "--select", "colour=red"]) == 2
    assert "select: drift has no axis 'colour'; its axes: arithmetic, block, dtype" in capsys.readouterr().err
    # an --out it cannot write: a clear error before any work, not a traceback after it
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["reproduce", "--out", str(blocker / "sub"), "--quiet"]) == 2
    assert "accuracy reproduce: error:" in capsys.readouterr().err
