"""Results tables keep their provenance, and are written atomically."""

import os

import numpy as np
import pandas as pd
import pytest

from accuracy import provenance


def _table():
    return pd.DataFrame({"method": ["demoivre", "phong"], "dtype": ["float32", "float32"],
                         "arithmetic": ["jax-jit", "numpy"], "metric": ["max_abs"] * 2,
                         "value": [1.5e-7, 2.5e-8]})


def test_round_trip_keeps_values_and_provenance(tmp_path):
    path = provenance.write_table(_table(), tmp_path / "t.parquet", seed=7, sizes={"k": 64},
                                  truth_prec=128)
    df = provenance.read_table(path)
    pd.testing.assert_frame_equal(df[list(_table().columns)], _table())
    info = df.attrs["provenance"]
    assert info["seed"] == 7 and info["sizes"] == {"k": 64} and info["truth_prec"] == 128
    assert info["versions"]["numpy"] == np.__version__
    assert info["xla_flags"] == os.environ.get("XLA_FLAGS", "")
    # the same facts as columns, so a concatenation of tables keeps them per row
    assert (df["seed"] == 7).all() and (df["truth_prec"] == 128).all()
    assert df["git_commit"].iloc[0] == info["git_commit"]


@pytest.mark.parametrize("rows", [0, 1, provenance.CONSTANT_BLOCK, provenance.CONSTANT_BLOCK * 2 + 3])
def test_constant_columns_have_every_row_at_any_length(tmp_path, rows):
    # the constant columns are one block repeated (chunks sharing its buffers): every row
    # holds the value, at lengths below, at and past the block, and the types are pandas'
    df = pd.DataFrame({"value": np.arange(rows, dtype=np.float64)})
    back = provenance.read_table(provenance.write_table(df, tmp_path / "t.parquet", seed=7, note="x" * 300))
    assert len(back) == rows and (back["seed"] == 7).all() and (back["note"] == "x" * 300).all()
    np.testing.assert_array_equal(back["value"], df["value"])
    # written as pandas would (large strings), read back as categories (one string a file,
    # not one a row), the table's own columns as written
    import pyarrow as pa
    import pyarrow.parquet as pq

    assert pq.read_schema(tmp_path / "t.parquet").field("note").type == pa.large_string()
    assert isinstance(back["note"].dtype, pd.CategoricalDtype) and back["value"].dtype == np.float64


def test_read_provenance_is_shared_by_derived_frames_and_read_only(tmp_path):
    import copy
    import pickle

    df = provenance.read_table(provenance.write_table(_table(), tmp_path / "t.parquet", seed=7))
    info = df.attrs["provenance"]
    # pandas deep-copies attrs at every operation: the provenance is shared, not copied
    assert copy.deepcopy(info) is info and df[df.value > 0].attrs["provenance"] is info
    with pytest.raises(TypeError, match="read-only"):
        info["seed"] = 8
    with pytest.raises(TypeError, match="read-only"):
        info.update(seed=8)
    assert info["seed"] == 7 and dict(info)["seed"] == 7
    back = pickle.loads(pickle.dumps(df))          # a frame sent to a worker keeps it
    assert back.attrs["provenance"] == info and type(back.attrs["provenance"]) is type(info)


def test_row_values_win_over_constant_provenance(tmp_path):
    # the table has per-row arithmetic; a run-wide arithmetic must not overwrite it
    path = provenance.write_table(_table(), tmp_path / "t.parquet", arithmetic="mixed")
    df = provenance.read_table(path)
    assert list(df["arithmetic"]) == ["jax-jit", "numpy"]
    assert df.attrs["provenance"]["arithmetic"] == "mixed"
    # and it reads back as the table's own column (not as a constant's category)
    assert not isinstance(df["arithmetic"].dtype, pd.CategoricalDtype)
    assert isinstance(df["git_commit"].dtype, pd.CategoricalDtype)


def test_commit_is_this_repository(tmp_path):
    state = provenance.git_state()
    if state["git_commit"] == "unknown":
        pytest.skip("not in a git checkout")
    assert len(state["git_commit"]) == 40 and int(state["git_commit"], 16) >= 0


def test_write_is_atomic_and_leaves_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "t.parquet"
    provenance.write_table(_table(), target, seed=1)
    before = target.read_bytes()

    import pyarrow.parquet as pq

    def broken(table, where, **kw):
        with open(where, "wb") as f:
            f.write(b"half a table")
        raise OSError("disk full")

    monkeypatch.setattr(pq, "write_table", broken)
    with pytest.raises(OSError):
        provenance.write_table(_table().iloc[:1], target, seed=2)
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.parquet"]


def test_same_inputs_same_table(tmp_path):
    a = provenance.write_table(_table(), tmp_path / "a.parquet", seed=3)
    b = provenance.write_table(_table(), tmp_path / "b.parquet", seed=3)
    pd.testing.assert_frame_equal(provenance.read_table(a), provenance.read_table(b))
    assert provenance.read_provenance(a) == provenance.read_provenance(b)


def test_missing_provenance_is_an_error(tmp_path):
    path = tmp_path / "plain.parquet"
    _table().to_parquet(path)
    with pytest.raises(ValueError, match="no accuracy provenance"):
        provenance.read_table(path)


def test_tables_and_report_lines_name_the_cpu(tmp_path):
    # the float16 rows' rounded values depend on AVX512-FP16 (native float16 FMAs or XLA's
    # float32 emulation): a table says which CPU made it, and so does a report's provenance line
    from accuracy.bench import machine
    from accuracy.studies._report import provenance_line

    df = provenance.read_table(provenance.write_table(_table(), tmp_path / "t.parquet", truth_prec=128))
    want = machine.cpu_model()
    assert (df["cpu"].str.startswith(want)).all()
    assert df["cpu"].iloc[0].endswith(("(with AVX512-FP16)", "(no AVX512-FP16)"))
    assert ("avx512_fp16" in machine.cpu_flags()) == df["cpu"].iloc[0].endswith("(with AVX512-FP16)")
    assert f"CPU {df['cpu'].iloc[0]}" in provenance_line(df)
    assert "CPU not recorded" in provenance_line(df.drop(columns="cpu"))
