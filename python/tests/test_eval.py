"""Evaluating case tables: the package gives ``railimpact eval``'s bits from numpy, a dict,
pyarrow, polars and pandas; the status column round-trips; bad input raises naming the key."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import railimpact
from conftest import STUDIES, run_cli, same_bits

STUDY = STUDIES / "paper_case1.toml"
COLUMNS = ["striking_car.speed_kmh", "lading.lower.mu", "lading.upper.mass_t", "solver.t_end_s"]
# Cases per table: enough for every lane of a few queues and both statuses; RK4 at the paper's
# step costs about 2 ms per case, and each test evaluates the table once or more.
N = 200


def cases(n: int = N, seed: int = 7) -> np.ndarray:
    """n cases of paper case 1 at 4-9 km/h; one in ten with t_end 0.2 s, too short to settle
    (status not_settled)."""
    rng = np.random.default_rng(seed)
    x = np.empty((n, len(COLUMNS)))
    x[:, 0] = rng.uniform(4.0, 9.0, n)
    x[:, 1] = rng.uniform(0.3, 0.5, n)
    x[:, 2] = rng.uniform(20.0, 40.0, n)
    x[:, 3] = np.where(np.arange(n) % 10 == 3, 0.2, 2.0)
    return x


@pytest.fixture(scope="module")
def reference(cli: Path, tmp_path_factory: pytest.TempPathFactory) -> pa.Table:
    """``railimpact eval`` of the cases, read back from its Parquet file."""
    d = tmp_path_factory.mktemp("eval")
    x = cases()
    lines = [",".join(COLUMNS)] + [",".join(repr(float(v)) for v in row) for row in x]
    (d / "cases.csv").write_text("\n".join(lines) + "\n")
    run_cli(cli, "eval", str(STUDY), "--cases", str(d / "cases.csv"), "--out", str(d / "out.parquet"), "--quiet")
    return pq.read_table(d / "out.parquet")



@pytest.fixture(scope="module")
def study() -> railimpact.Study:
    return railimpact.Study(STUDY)


def test_numpy_gives_the_command_lines_bits(study: railimpact.Study, reference: pa.Table) -> None:
    same_bits(pa.table(study.evaluate(cases(), COLUMNS)), reference)


def test_dict_pyarrow_polars_pandas_give_the_same_bits(study: railimpact.Study, reference: pa.Table) -> None:
    x = cases()
    columns = {name: x[:, j] for j, name in enumerate(COLUMNS)}
    for source in [columns, pa.table(columns), pl.DataFrame(columns), pd.DataFrame(columns)]:
        same_bits(pa.table(study.evaluate(source)), reference)


def test_result_reads_in_polars_and_pandas(study: railimpact.Study, reference: pa.Table) -> None:
    t = study.evaluate(cases(), COLUMNS)
    assert t.column_names == reference.column_names
    assert len(t) == t.num_rows == N
    df = pl.DataFrame(t)
    pdf = pd.DataFrame(pa.table(t).to_pandas())
    assert df.columns == list(pdf.columns) == reference.column_names
    for name in study.output_names():
        want = reference.column(name).to_numpy()
        assert np.array_equal(df[name].to_numpy(), want, equal_nan=want.dtype == np.float64), name
        assert np.array_equal(pdf[name].to_numpy(), want, equal_nan=want.dtype == np.float64), name
    assert df["status"].to_list() == reference.column("status").to_pylist()


def test_status_round_trips(study: railimpact.Study, reference: pa.Table) -> None:
    status = reference.column("status").to_pylist()
    assert set(status) >= {"ok", "not_settled"}, "the cases cover two statuses"
    assert [s for i, s in enumerate(status) if i % 10 == 3] == ["not_settled"] * (N // 10)
    outputs = [n for n in study.output_names() if n != "steps"]
    y, got = study.evaluate_array(cases(), COLUMNS, outputs, return_status=True)
    assert list(got) == status
    for j, name in enumerate(outputs):
        assert np.array_equal(y[:, j].view(np.uint64), reference.column(name).to_numpy().view(np.uint64)), name


def test_unknown_parameter_raises_naming_it(study: railimpact.Study) -> None:
    with pytest.raises(railimpact.RailimpactError, match="striking_car.sped_kmh"):
        study.evaluate({"striking_car.sped_kmh": np.array([6.0])})
    assert issubclass(railimpact.RailimpactError, ValueError)


def test_unknown_output_raises_naming_it(study: railimpact.Study) -> None:
    with pytest.raises(railimpact.RailimpactError, match="no_such_output"):
        study.evaluate_array(np.array([[6.0]]), ["striking_car.speed_kmh"], ["no_such_output"])


def test_missing_column_name_raises(study: railimpact.Study) -> None:
    with pytest.raises(railimpact.RailimpactError, match="columns"):
        study.evaluate(np.ones((3, 2)), ["striking_car.speed_kmh"])


def test_bad_value_raises_with_row_and_column(study: railimpact.Study) -> None:
    with pytest.raises(railimpact.RailimpactError, match=r"row 2, column `lading.upper.mass_t` = -1"):
        study.evaluate({"lading.upper.mass_t": np.array([30.0, -1.0])})


def test_null_in_arrow_raises_naming_the_column(study: railimpact.Study) -> None:
    with pytest.raises(railimpact.RailimpactError, match=r"row 2, column `striking_car.speed_kmh` = null"):
        study.evaluate(pa.table({"striking_car.speed_kmh": [6.0, None]}))


def test_arrow_integer_columns_read_as_numbers_and_text_is_refused(study: railimpact.Study) -> None:
    ints = study.evaluate(pa.table({"striking_car.speed_kmh": pa.array([6, 8], type=pa.int16())}))
    floats = study.evaluate(pa.table({"striking_car.speed_kmh": [6.0, 8.0]}))
    same_bits(pa.table(ints), pa.table(floats))
    with pytest.raises(railimpact.RailimpactError, match=r"column `striking_car.speed_kmh` has type Utf8, expected a number"):
        study.evaluate(pa.table({"striking_car.speed_kmh": ["6", "8"]}))


def test_bad_override_and_key_raise_naming_them(tmp_path: Path) -> None:
    with pytest.raises(railimpact.RailimpactError, match="striking_car.sped_kmh"):
        railimpact.Study(STUDY, set=["striking_car.sped_kmh=6"])
    with pytest.raises(railimpact.RailimpactError, match="speed_kmh"):
        railimpact.Study(STUDY, set=["striking_car.speed_kmh=-400"])
    with pytest.raises(railimpact.RailimpactError, match="nope.toml"):
        railimpact.Study(tmp_path / "nope.toml")


def test_study_from_a_string_matches_the_file(study: railimpact.Study) -> None:
    s = railimpact.Study.from_toml(STUDY.read_text(), base_dir=STUDIES, name="case1")
    assert s.file == "case1"
    x = cases(50)
    a = study.evaluate_array(x, COLUMNS, ["peak_coupler_force_n"])
    b = s.evaluate_array(x, COLUMNS, ["peak_coupler_force_n"])
    assert np.array_equal(a, b)


def test_params_list_names_values_units_and_distributions(cli: Path) -> None:
    import json

    mc = STUDIES / "securement_direct.toml"
    listed = json.loads(run_cli(cli, "params", str(mc), "--json").stdout)
    params = railimpact.Study(mc).params()
    assert [(p.name, p.value, p.unit) for p in params] == [(p["name"], p["value"], p["unit"]) for p in listed]
    by_name = {p.name: p for p in params}
    assert by_name["striking_car.speed_kmh"].distribution == (
        "truncnormal",
        {"mean": 6.0, "sd": 1.2, "min": 3.0, "max": 10.0},
    )
    assert by_name["struck_car.mass_t"].distribution is None
    assert [p.name for p in railimpact.Study(mc).random_inputs()] == ["striking_car.speed_kmh", "lading.coil.mu"]
