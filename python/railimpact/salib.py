"""SALib adapters: the problem dictionary of a study's random inputs and an evaluate function.

    from SALib.sample import sobol as sample
    from SALib.analyze import sobol
    import railimpact, railimpact.salib as rs
    study = railimpact.Study("studies/securement_direct.toml")
    problem = rs.problem(study)
    X = sample.sample(problem, 1024)
    Y = rs.evaluate(study, X, "slip_lading_1_m")
    Si = sobol.analyze(problem, Y)

SALib samples independent inputs: a study with ``[[sampling.correlation]]`` is refused. Its
distributions map to SALib's ``unif``, ``triang``, ``norm``, ``truncnorm``, ``lognorm`` and
``weibull``; ``beta`` and ``discrete`` have no SALib counterpart and are refused.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from . import RailimpactError

if TYPE_CHECKING:
    from . import Study

__all__ = ["evaluate", "problem"]


def _bounds(name: str, kind: str, p: dict[str, Any]) -> tuple[list[float], str]:
    if kind == "uniform":
        return [p["min"], p["max"]], "unif"
    if kind == "triangular":
        # SALib: [lower, upper, mode as a fraction of the width].
        return [p["min"], p["max"], (p["mode"] - p["min"]) / (p["max"] - p["min"])], "triang"
    if kind == "normal":
        return [p["mean"], p["sd"]], "norm"
    if kind == "truncnormal":
        return [p["min"], p["max"], p["mean"], p["sd"]], "truncnorm"
    if kind == "lognormal":
        # SALib's lognorm takes the mean and sd of ln X.
        s2 = math.log1p(p["cov"] ** 2)
        return [math.log(p["mean"]) - 0.5 * s2, math.sqrt(s2)], "lognorm"
    if kind == "weibull":
        return [p["shape"], p["scale"]], "weibull"
    raise RailimpactError(f"{name}: dist = {kind!r} has no SALib counterpart")


def problem(study: Study) -> dict[str, Any]:
    """SALib's problem dictionary (``num_vars``, ``names``, ``bounds``, ``dists``) of the
    study's random inputs, in file order."""
    if study.correlations():
        raise RailimpactError(f"{study.file}: sampling.correlation: SALib samples independent inputs only")
    names, bounds, dists = [], [], []
    for p in study.random_inputs():
        assert p.distribution is not None
        b, d = _bounds(p.name, *p.distribution)
        names.append(p.name)
        bounds.append(b)
        dists.append(d)
    if not names:
        raise RailimpactError(f"{study.file}: no parameter is random: there is no problem to sample")
    return {"num_vars": len(names), "names": names, "bounds": bounds, "dists": dists}


def evaluate(
    study: Study,
    x: Any,
    outputs: str | Sequence[str],
    inputs: Sequence[str] | None = None,
    *,
    threads: int | None = None,
) -> np.ndarray:
    """The outputs of the rows of ``x`` (columns: ``inputs``, default the problem's names):
    1-D for one output name, cases x outputs for a list. One lockstep batch."""
    names = list(inputs) if inputs is not None else [p.name for p in study.random_inputs()]
    one = isinstance(outputs, str)
    outs = [outputs] if isinstance(outputs, str) else list(outputs)
    y = study.evaluate_array(x, names, outs, threads=threads)
    return y[:, 0] if one else y
