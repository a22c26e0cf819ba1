"""Bad input in the wrong form is refused as bad input: every case below raises
:class:`railimpact.RailimpactError` with one line naming the Python keyword (``samples=-1``, not
``--samples``) or the column, never numpy's ``ValueError``, a ``TypeError`` or an
``OverflowError``. Numbers given as text are refused on every path, as the Arrow path refuses a
text column."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pyarrow as pa
import pytest

import railimpact
from conftest import STUDIES

CASE1 = STUDIES / "paper_case1.toml"
MC = STUDIES / "securement_direct.toml"
SPEED = "striking_car.speed_kmh"
MASS = "lading.upper.mass_t"
FORCE = ["peak_coupler_force_n"]


def refused(call: Callable[[], Any], *needles: str) -> str:
    """The one-line RailimpactError of ``call()``, holding every needle and no command-line option."""
    with pytest.raises(railimpact.RailimpactError) as info:
        call()
    assert type(info.value) is railimpact.RailimpactError
    text = str(info.value)
    assert "\n" not in text, text
    for needle in needles:
        assert needle in text, (needle, text)
    assert not re.search(r"--[a-z]", text), f"names a command-line option: {text}"
    return text


@pytest.fixture(scope="module")
def case1() -> railimpact.Study:
    return railimpact.Study(CASE1)


@pytest.fixture(scope="module")
def mc() -> railimpact.Study:
    return railimpact.Study(MC)


# Numbers as text, on every path.


def test_a_numpy_array_of_text_is_refused_naming_the_column(case1: railimpact.Study) -> None:
    refused(lambda: case1.evaluate(np.array([["6", "x"]]), [SPEED, MASS]), f"`{SPEED}`", "expected a number")
    refused(lambda: case1.evaluate({MASS: np.array(["30", "x"])}), f"`{MASS}`", "expected a number")
    refused(lambda: case1.evaluate_array(np.array([["6"], ["x"]]), [SPEED], FORCE), "x", f"`{SPEED}`")


def test_numbers_as_text_are_refused_on_every_path(case1: railimpact.Study) -> None:
    text = np.array(["6", "30"])
    # The Arrow path's refusal, which the others now share.
    refused(lambda: case1.evaluate(pa.table({SPEED: ["6", "30"]})), f"`{SPEED}`", "expected a number")
    refused(lambda: case1.evaluate(text.reshape(-1, 1), [SPEED]), f"`{SPEED}`", "expected a number")
    refused(lambda: case1.evaluate({SPEED: text}), f"`{SPEED}`", "expected a number")
    refused(lambda: case1.evaluate({SPEED: ["6", "30"]}), f"`{SPEED}`", "expected a number")
    refused(lambda: case1.evaluate([["6"], ["30"]], [SPEED]), f"`{SPEED}`", "expected a number")
    refused(lambda: case1.evaluate_array(text, [SPEED], FORCE), f"`{SPEED}`", "expected a number")
    refused(lambda: case1.evaluate_array(text.astype(object), [SPEED], FORCE), f"`{SPEED}`", "expected a number")
    import railimpact.salib as rs

    refused(lambda: rs.evaluate(case1, text.reshape(-1, 1), "peak_coupler_force_n", [SPEED]), f"`{SPEED}`", "expected a number")
    # Booleans are not numbers either (the Arrow path refuses them too).
    refused(lambda: case1.evaluate({SPEED: np.array([True, False])}), f"`{SPEED}`", "expected a number")
    # Integers are numbers, on every path.
    ints = np.array([6, 8])
    a = case1.evaluate_array(ints, [SPEED], FORCE)
    assert np.array_equal(a, case1.evaluate_array(ints.astype(np.float64), [SPEED], FORCE))
    assert len(case1.evaluate({SPEED: ints})) == 2


def test_arrays_of_the_wrong_shape_are_refused_naming_the_argument(case1: railimpact.Study) -> None:
    refused(lambda: case1.evaluate(np.ones((2, 1, 1)), [SPEED]), "cases", "3-D")
    refused(lambda: case1.evaluate(np.ones(2), [SPEED]), "cases", "1-D")
    refused(lambda: case1.evaluate_array(np.ones((2, 1, 1)), [SPEED], FORCE), "x", "3-D")
    refused(lambda: case1.evaluate_array(np.float64(6.0), [SPEED], FORCE), "x", "0-D")
    refused(lambda: case1.evaluate({SPEED: np.ones((2, 2))}), f"`{SPEED}`", "2-D")
    refused(lambda: case1.evaluate([[6.0], [7.0, 8.0]], [SPEED]), "cases")
    refused(lambda: case1.evaluate(np.ones((2, 1))), "columns")
    refused(lambda: case1.evaluate(pa.table({SPEED: [6.0]}), [SPEED]), "columns")


def test_names_given_as_one_string_are_refused(case1: railimpact.Study) -> None:
    refused(lambda: case1.evaluate_array(np.ones((2, 1)), SPEED, FORCE), "inputs")
    refused(lambda: case1.evaluate_array(np.ones((2, 1)), [SPEED], "peak_coupler_force_n"), "outputs")
    refused(lambda: case1.evaluate(np.ones((2, 1)), SPEED), "columns")
    refused(lambda: railimpact.Study(CASE1, set="striking_car.speed_kmh=6"), "set")


# Counts: negative or not integers, refused by their keyword, not overflowed.


def test_negative_thread_counts_are_refused(case1: railimpact.Study, mc: railimpact.Study, tmp_path: Path) -> None:
    x = np.full((2, 1), 6.0)
    refused(lambda: case1.evaluate(x, [SPEED], threads=-1), "threads=-1: must be >= 1")
    refused(lambda: case1.evaluate({SPEED: x[:, 0]}, threads=-1), "threads=-1: must be >= 1")
    refused(lambda: case1.evaluate_array(x, [SPEED], FORCE, threads=-1), "threads=-1: must be >= 1")
    refused(lambda: railimpact.Study(CASE1, threads=-1), "threads=-1: must be >= 1")
    refused(lambda: railimpact.Study.from_toml(CASE1.read_text(), base_dir=STUDIES, threads=-1), "threads=-1")
    refused(lambda: mc.run(samples=8, seed=1, out=tmp_path / "r", threads=-1), "threads=-1: must be >= 1")
    later = railimpact.Study(CASE1)
    later.threads = -1  # the attribute, set after construction
    refused(lambda: later.evaluate_array(x, [SPEED], FORCE), "threads=-1: must be >= 1")
    refused(lambda: case1.evaluate_array(x, [SPEED], FORCE, threads=2**70), f"threads={2**70}")
    refused(lambda: case1.evaluate_array(x, [SPEED], FORCE, threads=4096), "threads=4096: must be <= 1024")


def test_negative_counts_and_seeds_are_refused(mc: railimpact.Study, tmp_path: Path) -> None:
    out = tmp_path / "x"
    rare = {"quantity": "slip_lading_1_m", "threshold": 1.0, "out": out}
    refused(lambda: mc.run(samples=-1, seed=1, out=out), "samples=-1: must be >= 1")
    refused(lambda: mc.run(samples=8, seed=-1, out=out), "seed=-1: must be >= 0")
    refused(lambda: mc.run(samples=8, seed=2**64, out=out), f"seed={2**64}: must be <= {2**64 - 1}")
    refused(lambda: mc.run(samples=8, seed=1, out=out, shard=(-1, 2)), "shard=(-1, 2)")
    refused(lambda: mc.rare(seed=-1, **rare), "seed=-1: must be >= 0")
    refused(lambda: mc.rare(seed=1, per_level=-5, **rare), "per_level=-5: must be >= 1")
    refused(lambda: mc.rare(seed=1, max_levels=-1, **rare), "max_levels=-1: must be >= 1")
    refused(lambda: mc.sensitivity(samples=-1, seed=1, out=out), "samples=-1: must be >= 1")
    refused(lambda: mc.sensitivity(samples=64, seed=-1, out=out), "seed=-1: must be >= 0")
    refused(lambda: mc.sensitivity(samples=64, seed=1, out=out, bootstrap=-1), "bootstrap=-1: must be between 100 and 100000")
    assert not out.exists()


def test_counts_and_numbers_of_the_wrong_type_are_refused(mc: railimpact.Study, tmp_path: Path) -> None:
    out = tmp_path / "x"
    refused(lambda: mc.run(samples="6", seed=1, out=out), "samples='6': must be an integer")  # type: ignore[arg-type]
    refused(lambda: mc.run(samples=6.0, seed=1, out=out), "samples=6.0: must be an integer")  # type: ignore[arg-type]
    refused(lambda: mc.run(samples=True, seed=1, out=out), "samples=True: must be an integer")
    refused(lambda: mc.run(samples=8, seed=1, out=out, level="0.9"), "level='0.9': must be a number")  # type: ignore[arg-type]
    refused(lambda: mc.run(samples=8, seed=1, out=out, thresholds={"slip_lading_1_m": "0.3"}),  # type: ignore[dict-item]
            "thresholds['slip_lading_1_m']='0.3': must be a number")
    refused(lambda: mc.run(samples=8, seed=1, out=5), "out=5")  # type: ignore[arg-type]
    refused(lambda: mc.rare(quantity="slip_lading_1_m", threshold="1", seed=1, out=out), "threshold='1': must be a number")  # type: ignore[arg-type]
    refused(lambda: mc.rare(quantity=["slip_lading_1_m"], threshold=1.0, seed=1, out=out), "quantity")  # type: ignore[arg-type]
    refused(lambda: mc.evaluate_array(np.ones((1, 2)), ["striking_car.speed_kmh", "lading.coil.mu"], FORCE, threads="2"),  # type: ignore[arg-type]
            "threads='2': must be an integer")
    # numpy's integers are integers.
    got = mc.evaluate_array(np.array([[6.0, 0.2]]), ["striking_car.speed_kmh", "lading.coil.mu"], FORCE, threads=np.int64(1))
    assert got.shape == (1, 1)
    assert not out.exists()


# The library's checks of the workflows' options, named by the Python keywords.


def test_workflow_refusals_name_the_python_keywords(mc: railimpact.Study, tmp_path: Path) -> None:
    out = tmp_path / "x"
    rare: dict[str, Any] = {"quantity": "slip_lading_1_m", "threshold": 1.0, "seed": 1, "out": out}
    refused(lambda: mc.run(samples=0, seed=1, out=out), "samples=0: must be >= 1")
    refused(lambda: mc.run(samples=8, seed=1, out=out, target_cov=0.1, shard=(1, 2)), "target_cov", "shard")
    refused(lambda: mc.run(samples=8, seed=1, out=out, thresholds={"no_such": 0.1}), "thresholds", "no_such")
    refused(lambda: mc.rare(**{**rare, "per_level": 7}), "per_level=7 with p0=0.1")
    refused(lambda: mc.rare(**{**rare, "p0": 0.9}), "p0=0.9: must lie in (0, 0.5]")
    refused(lambda: mc.rare(**{**rare, "max_levels": 0}), "max_levels=0: must be >= 1")
    refused(lambda: mc.rare(**{**rare, "max_undecided_share": 1.5}), "max_undecided_share=1.5: must lie in [0, 1]")
    refused(lambda: mc.rare(**{**rare, "threshold": float("nan")}), "threshold=NaN: must be a finite number")
    refused(lambda: mc.rare(**{**rare, "quantity": "no_such"}), "quantity='no_such'")
    refused(lambda: mc.sensitivity(samples=4, seed=1, out=out), "samples=4: must be >=")
    refused(lambda: mc.sensitivity(samples=64, seed=1, out=out, thresholds={"no_such": 0.1}), "thresholds", "no_such")
    assert not out.exists()


def test_a_bad_override_names_the_set_keyword() -> None:
    text = refused(lambda: railimpact.Study(CASE1, set=["striking_car.sped_kmh=6"]), "striking_car.sped_kmh")
    assert "set" in text


# The OpenTURNS adapter's discrete law.


def test_a_discrete_input_is_openturns_finite_discrete_law_without_a_warning(capfd: pytest.CaptureFixture[str]) -> None:
    import openturns as ot

    import railimpact.openturns as rot

    d = rot.marginal("discrete", {"values": [20.0, 30.0, 40.0], "weights": [1.0, 2.0, 1.0]})
    assert d.getClassName() == "FiniteDiscreteDistribution"
    assert list(d.getSupport().asPoint()) == [20.0, 30.0, 40.0]
    assert list(d.getProbabilities()) == pytest.approx([0.25, 0.5, 0.25])
    study = railimpact.Study(CASE1, set=['lading.upper.mass_t={ dist = "discrete", values = [20.0, 30.0], weights = [0.3, 0.7] }'])
    law = rot.distribution(study)
    assert law.getMarginal(0).computePDF(ot.Point([30.0])) == pytest.approx(0.7)
    captured = capfd.readouterr()
    assert "deprecated" not in captured.out + captured.err, captured
