"""OpenTURNS adapters: the study as an ``ot.Function`` whose sample evaluation is one lockstep
batch, and its input model as an OpenTURNS distribution (the marginals and Gaussian copula that
``railimpact run`` samples).

    import openturns as ot
    import railimpact, railimpact.openturns as rot
    study = railimpact.Study("studies/securement_direct.toml")
    X = rot.distribution(study)
    g = rot.function(study, ["slip_lading_1_m"])
    event = ot.ThresholdEvent(ot.CompositeRandomVector(g, ot.RandomVector(X)), ot.Greater(), 0.05)

The function's inputs are the study's random inputs, in file order (``X.getDescription()``);
its outputs the chosen per-case outputs (``study.output_names()``), in their units. A sample of
any size is evaluated in one call of the kernel (``func_sample``), so give the algorithms a
large block size (``setBlockSize``): OpenTURNS' default is 1, one point per call.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
import openturns as ot  # type: ignore[import-untyped]

from . import RailimpactError

if TYPE_CHECKING:
    from . import Study

__all__ = ["distribution", "function", "marginal"]


def marginal(kind: str, p: dict[str, Any]) -> ot.Distribution:
    """The OpenTURNS distribution of a study file's ``{ dist = kind, ... }``."""
    if kind == "normal":
        return ot.Normal(p["mean"], p["sd"])
    if kind == "truncnormal":
        return ot.TruncatedNormal(p["mean"], p["sd"], p["min"], p["max"])
    if kind == "lognormal":
        # The study's mean and coefficient of variation are those of the variable itself.
        return ot.LogNormalMuSigma(p["mean"], p["mean"] * p["cov"], 0.0).getDistribution()
    if kind == "uniform":
        return ot.Uniform(p["min"], p["max"])
    if kind == "triangular":
        return ot.Triangular(p["min"], p["mode"], p["max"])
    if kind == "beta":
        return ot.Beta(p["alpha"], p["beta"], p["min"], p["max"])
    if kind == "weibull":
        return ot.WeibullMin(p["scale"], p["shape"])
    if kind == "discrete":
        # OpenTURNS 1.28 deprecates UserDefined "in favor of FiniteDiscreteDistribution" (its
        # warning, on every call); older releases have only UserDefined.
        finite = getattr(ot, "FiniteDiscreteDistribution", None) or ot.UserDefined
        return finite(ot.Sample([[v] for v in p["values"]]), p["weights"])
    raise RailimpactError(f"dist = {kind!r}: no OpenTURNS counterpart")


def distribution(study: Study) -> ot.Distribution:
    """The joint law of the study's random inputs: its marginals joined by the Gaussian copula
    of its ``[[sampling.correlation]]`` (Spearman rho_s, Pearson 2 sin(pi rho_s / 6) of the
    normal scores, as ``railimpact run`` samples), or independent."""
    inputs = study.random_inputs()
    if not inputs:
        raise RailimpactError(f"{study.file}: no parameter is random: there is no input distribution")
    marginals = []
    for p in inputs:
        assert p.distribution is not None
        kind, params = p.distribution
        marginals.append(marginal(kind, params))
    d = len(marginals)
    correlations = study.correlations()
    if correlations:
        r = ot.CorrelationMatrix(d)
        for i, j, rho_s in correlations:
            r[i, j] = 2.0 * math.sin(math.pi * rho_s / 6.0)
        copula: ot.Distribution = ot.NormalCopula(r)
    else:
        copula = ot.IndependentCopula(d)
    joint_cls = getattr(ot, "JointDistribution", None) or ot.ComposedDistribution
    joint = joint_cls(marginals, copula)
    joint.setDescription([p.name for p in inputs])
    return joint


def function(
    study: Study,
    outputs: Sequence[str],
    inputs: Sequence[str] | None = None,
    *,
    threads: int | None = None,
    calls: list[int] | None = None,
) -> ot.Function:
    """The study as an ``ot.Function`` of ``inputs`` (default: its random inputs) to
    ``outputs``. A sample is one lockstep batch with the lock released; ``calls``, if given,
    collects the size of every evaluated sample."""
    names = list(inputs) if inputs is not None else [p.name for p in study.random_inputs()]
    outs = list(outputs)
    known = study.output_names()
    for o in outs:
        if o not in known:
            raise RailimpactError(
                f"outputs {o}: not a per-case output of {study.file} (one of: {', '.join(known)})"
            )

    def sample(x: Any) -> Any:
        a = np.asarray(x, dtype=np.float64)
        if calls is not None:
            calls.append(a.shape[0])
        return study.evaluate_array(a, names, outs, threads=threads)

    def point(x: Any) -> Any:
        return sample(np.asarray(x, dtype=np.float64).reshape(1, -1))[0]

    f = ot.PythonFunction(len(names), len(outs), point, func_sample=sample)
    f.setInputDescription(names)
    f.setOutputDescription(outs)
    return f
