"""The OpenTURNS and SALib adapters: subset simulation on the package's function and
distribution covers a probability known in closed form, with whole blocks per call; the
distribution is the law ``run`` samples; SALib's Sobol' indices agree with
``railimpact sensitivity``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import openturns as ot
import pyarrow as pa
import pytest
from scipy import stats

import railimpact
import railimpact.openturns as rot
import railimpact.salib as rs
from conftest import STUDIES

CASE1 = STUDIES / "paper_case1.toml"
SPEED = 'striking_car.speed_kmh={ dist = "truncnormal", mean = 6.0, sd = 1.0, min = 3.0, max = 10.0 }'
ADAPTIVE = 'solver.method="adaptive"'


def test_subset_sampling_covers_a_closed_form_probability() -> None:
    """One random input, the speed V ~ truncnormal(6, 1) on [3, 10] km/h, and an output that
    grows with it (the peak coupler force, checked on a grid): P(F(V) > F(v*)) = P(V > v*) =
    1e-3 exactly, with v* the speed's 0.999 quantile."""
    study = railimpact.Study(CASE1, set=[SPEED, ADAPTIVE])
    law = rot.distribution(study)
    grid = np.linspace(3.0, 10.0, 57)
    force = study.evaluate_array(grid, ["striking_car.speed_kmh"], ["peak_coupler_force_n"])[:, 0]
    assert np.all(np.diff(force) > 0), "the premise: the force grows with the speed"
    p = 1e-3
    v_star = law.computeQuantile(1.0 - p)[0]
    threshold = study.evaluate_array([[v_star]], ["striking_car.speed_kmh"], ["peak_coupler_force_n"])[0, 0]

    # The check is on the spread of independent runs, not on one run's own interval.
    # OpenTURNS' settings as docs/python.md advises: 1 / p0 = 10 blocks per level (its Markov
    # chains take one step per block), each block the N p0 = 100 chains' points, N = 1000.
    steps, block = 10, 100
    estimates = []
    for seed in range(1, 7):
        calls: list[int] = []
        g = rot.function(study, ["peak_coupler_force_n"], calls=calls)
        ot.RandomGenerator.SetSeed(seed)
        event = ot.ThresholdEvent(ot.CompositeRandomVector(g, ot.RandomVector(law)), ot.Greater(), threshold)
        algo = ot.SubsetSampling(event)
        algo.setMaximumOuterSampling(steps)
        algo.setBlockSize(block)
        algo.run()
        estimates.append(algo.getResult().getProbabilityEstimate())
        assert algo.getStepsNumber() >= 3
        # Whole blocks: every call of the function is one block.
        assert calls == [block] * (steps * algo.getStepsNumber()), f"points per call: {calls}"
    mean, sd = float(np.mean(estimates)), float(np.std(estimates, ddof=1))
    assert abs(mean - p) < 3.0 * sd / np.sqrt(len(estimates)), (estimates, p)


# The answer of docs/python.md's rare case, P(slip_lading_1_m > 1 m) on securement_direct.toml,
# by crude Monte Carlo: `railimpact run studies/securement_direct.toml --samples 10000000
# --seed 2026 --target-cov 0.1 --threshold slip_lading_1_m=1.0` stops after 2 278 400 cases at
# 4.39e-5 [3.57e-5, 5.34e-5] (100 exceedances).
SECUREMENT_P = 4.39e-5


def test_the_documented_openturns_settings_hold_the_answer_of_the_documented_case() -> None:
    """docs/python.md's settings (10 blocks of 500 per level) on its case: each run's 95 %
    interval holds the crude Monte Carlo answer (ten seeds of examples/openturns_subset.py did;
    two run here)."""
    study = railimpact.Study(STUDIES / "securement_direct.toml")
    law = rot.distribution(study)
    for seed in (1, 2):
        g = rot.function(study, ["slip_lading_1_m"])
        ot.RandomGenerator.SetSeed(seed)
        event = ot.ThresholdEvent(ot.CompositeRandomVector(g, ot.RandomVector(law)), ot.Greater(), 1.0)
        algo = ot.SubsetSampling(event)
        algo.setMaximumOuterSampling(10)
        algo.setBlockSize(500)
        algo.run()
        result = algo.getResult()
        p, sd = result.getProbabilityEstimate(), result.getStandardDeviation()
        assert abs(p - SECUREMENT_P) <= 1.96 * sd, (seed, p, sd)


def test_the_distribution_is_the_law_run_samples(tmp_path: Path) -> None:
    study = railimpact.Study(STUDIES / "securement_direct.toml")
    law = rot.distribution(study)
    assert list(law.getDescription()) == ["striking_car.speed_kmh", "lading.coil.mu"]
    cases = pa.table(study.run(samples=400, seed=3, out=tmp_path / "mc")["cases"])
    for j, name in enumerate(law.getDescription()):
        drawn = cases.column(name).to_numpy()
        marginal = law.getMarginal(j)
        test = stats.kstest(drawn, lambda v: np.array([marginal.computeCDF(float(t)) for t in np.atleast_1d(v)]))
        assert test.pvalue > 1e-3, (name, test)


def test_the_copula_is_the_gaussian_one_of_the_rank_correlations() -> None:
    text = (CASE1.read_text() + "\n[[sampling.correlation]]\nbetween = [\"striking_car.speed_kmh\", \"lading.lower.mu\"]\nspearman = 0.5\n")
    study = railimpact.Study.from_toml(
        text, base_dir=STUDIES, set=[SPEED, 'lading.lower.mu={ dist = "uniform", min = 0.3, max = 0.5 }']
    )
    law = rot.distribution(study)
    assert law.getCopula().getImplementation().getClassName() == "NormalCopula"
    assert law.getSpearmanCorrelation()[0, 1] == pytest.approx(0.5, abs=1e-9)


def test_salib_sobol_indices_agree_with_railimpact_sensitivity(tmp_path: Path) -> None:
    from SALib.analyze import sobol
    from SALib.sample import sobol as saltelli

    study = railimpact.Study(
        CASE1,
        set=[
            'striking_car.speed_kmh={ dist = "uniform", min = 5.0, max = 8.0 }',
            'lading.lower.mu={ dist = "uniform", min = 0.3, max = 0.5 }',
            ADAPTIVE,
        ],
    )
    problem = rs.problem(study)
    assert problem["names"] == ["striking_car.speed_kmh", "lading.lower.mu"]
    n = 512
    x = saltelli.sample(problem, n, calc_second_order=False, seed=11)
    quantity = "slip_lading_1_m"
    si = sobol.analyze(problem, rs.evaluate(study, x, quantity), calc_second_order=False, seed=11)
    ours = pa.table(study.sensitivity(samples=n, seed=11, out=tmp_path / "sens", bootstrap=200)["sobol"]).to_pylist()
    for j, name in enumerate(problem["names"]):
        row = next(r for r in ours if r["quantity"] == quantity and r["parameter"] == name)
        for key in ("s1", "st"):
            theirs, half = si[key.upper()][j], si[key.upper() + "_conf"][j]
            ours_half = 0.5 * (row[key + "_high"] - row[key + "_low"])
            assert abs(row[key] - theirs) <= half + ours_half, (name, key, row, theirs, half)


def test_salib_refuses_correlated_inputs_naming_the_study() -> None:
    text = CASE1.read_text() + "\n[[sampling.correlation]]\nbetween = [\"striking_car.speed_kmh\", \"lading.lower.mu\"]\nspearman = 0.5\n"
    study = railimpact.Study.from_toml(
        text, base_dir=STUDIES, name="corr.toml",
        set=[SPEED, 'lading.lower.mu={ dist = "uniform", min = 0.3, max = 0.5 }'],
    )
    with pytest.raises(railimpact.RailimpactError, match="corr.toml"):
        rs.problem(study)
