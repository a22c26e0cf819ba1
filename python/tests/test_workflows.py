"""``run``, ``rare`` and ``sensitivity`` from Python write what the command line writes, bit for
bit, and return its tables."""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

import railimpact
from conftest import STUDIES, run_cli, same_bits

STUDY = STUDIES / "securement_direct.toml"



def test_run_writes_the_command_lines_folder(cli: Path, tmp_path: Path) -> None:
    study = railimpact.Study(STUDY)
    got = study.run(samples=96, seed=4, out=tmp_path / "py", thresholds={"slip_lading_1_m": 0.02}, threads=2)
    run_cli(cli, "run", str(STUDY), "--samples", "96", "--seed", "4", "--out", str(tmp_path / "cli"),
            "--threshold", "slip_lading_1_m=0.02", "--quiet")
    for name in ["cases", "exceedance", "fragility"]:
        same_bits(pa.table(got[name]), pq.read_table(tmp_path / "cli" / f"{name}.parquet"))
        same_bits(pq.read_table(tmp_path / "py" / f"{name}.parquet"), pq.read_table(tmp_path / "cli" / f"{name}.parquet"))


def test_rare_writes_the_command_lines_folder(cli: Path, tmp_path: Path) -> None:
    study = railimpact.Study(STUDY)
    got = study.rare(quantity="slip_lading_1_m", threshold=0.05, seed=2, per_level=200, out=tmp_path / "py",
                     max_undecided_share=0.02)
    run_cli(cli, "rare", str(STUDY), "--quantity", "slip_lading_1_m", "--threshold", "0.05", "--seed", "2",
            "--per-level", "200", "--max-undecided-share", "0.02", "--out", str(tmp_path / "cli"), "--quiet")
    for name in ["levels", "tail"]:
        same_bits(pa.table(got[name]), pq.read_table(tmp_path / "cli" / f"{name}.parquet"))
    assert got["rare"]["probability"] > 0
    assert got["rare"]["max_undecided_share"] == 0.02


def test_sensitivity_writes_the_command_lines_folder(cli: Path, tmp_path: Path) -> None:
    study = railimpact.Study(STUDY)
    got = study.sensitivity(samples=64, seed=9, bootstrap=100, out=tmp_path / "py")
    run_cli(cli, "sensitivity", str(STUDY), "--samples", "64", "--seed", "9", "--bootstrap", "100",
            "--out", str(tmp_path / "cli"), "--quiet")
    for name in ["sobol", "regression"]:
        same_bits(pa.table(got[name]), pq.read_table(tmp_path / "cli" / f"{name}.parquet"))


def test_workflow_options_are_checked_like_the_command_lines(tmp_path: Path) -> None:
    study = railimpact.Study(STUDY)
    for kwargs, needle in [({"level": 1.5}, "level=1.5"), ({"threads": 0}, "threads=0")]:
        try:
            study.run(samples=8, seed=1, out=tmp_path / "x", **kwargs)  # type: ignore[arg-type]
        except railimpact.RailimpactError as e:
            assert needle in str(e)
        else:
            raise AssertionError(kwargs)
    try:
        study.rare(quantity="slip_lading_1_m", threshold=1.0, seed=1, out=tmp_path / "z", max_undecided_share=1.5)
    except railimpact.RailimpactError as e:
        assert "max_undecided_share=1.5" in str(e)
    else:
        raise AssertionError("max_undecided_share=1.5 accepted")
    try:
        study.rare(quantity="no_such", threshold=1.0, seed=1, out=tmp_path / "y")
    except railimpact.RailimpactError as e:
        assert "no_such" in str(e)
    else:
        raise AssertionError("unknown quantity accepted")
