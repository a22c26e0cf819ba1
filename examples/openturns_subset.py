"""OpenTURNS subset simulation on a securement study, with railimpact as the model.

P(slip of the coil > threshold) for the chained coil of studies/securement_direct.toml: the
study's random inputs as an OpenTURNS distribution, the study as an ``ot.Function`` whose every
block of points is one lockstep batch of the kernel.

OpenTURNS' SubsetSampling draws ``MaximumOuterSampling x BlockSize`` points per level, and its
Markov chains move from block to block: the ``N p0`` chains of a level (p0 = 0.1) take their
``1 / p0`` steps when there are ``1 / p0`` blocks of ``N p0`` points. With one block of N per
level every point is a single step from its seed, and the estimate is biased low
(docs/python.md has the measurement).

    python examples/openturns_subset.py                      # 5000 points per level
    python examples/openturns_subset.py --per-level 500      # what CI runs
    python examples/openturns_subset.py --seeds 10 --reference 3.8e-5          # the docs' figures
    python examples/openturns_subset.py --seeds 10 --reference 3.8e-5 \\
        --per-level 2000 --chain-steps 1                     # the biased setting, for comparison
"""

from __future__ import annotations

import argparse
from pathlib import Path

import openturns as ot

import railimpact
import railimpact.openturns as rot

STUDY = Path(__file__).resolve().parents[1] / "studies" / "securement_direct.toml"

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--per-level", type=int, default=5000, help="points per level, N")
parser.add_argument(
    "--chain-steps",
    type=int,
    default=10,
    help="blocks per level (setMaximumOuterSampling); the block size is N / chain-steps. "
    "10 = 1 / p0: each chain takes its 10 steps",
)
parser.add_argument("--threshold", type=float, default=1.0, help="slip of the coil (m)")
parser.add_argument("--seed", type=int, default=1)
parser.add_argument("--seeds", type=int, default=1, help="independent runs, seeds SEED, SEED+1, ...")
parser.add_argument("--reference", type=float, help="the answer, to count the intervals that hold it")
args = parser.parse_args()
if args.per_level % args.chain_steps:
    parser.error(f"--per-level {args.per_level} is not a whole number of --chain-steps {args.chain_steps} blocks")

study = railimpact.Study(STUDY)
inputs = rot.distribution(study)  # truncated normal speed, lognormal friction
covered = 0
for seed in range(args.seed, args.seed + args.seeds):
    calls: list[int] = []
    model = rot.function(study, ["slip_lading_1_m"], calls=calls)
    ot.RandomGenerator.SetSeed(seed)
    output = ot.CompositeRandomVector(model, ot.RandomVector(inputs))
    event = ot.ThresholdEvent(output, ot.Greater(), args.threshold)
    algo = ot.SubsetSampling(event)
    algo.setMaximumOuterSampling(args.chain_steps)  # blocks per level: one step of every chain each
    algo.setBlockSize(args.per_level // args.chain_steps)  # one call of the kernel per block
    algo.run()
    result = algo.getResult()
    p, sd = result.getProbabilityEstimate(), result.getStandardDeviation()
    lo, hi = p - 1.96 * sd, p + 1.96 * sd
    line = f"seed {seed}: P(slip_lading_1_m > {args.threshold} m) = {p:.3e}  (95 % interval [{lo:.3e}, {hi:.3e}])"
    if args.reference is not None:
        holds = lo <= args.reference <= hi
        covered += holds
        line += f"  {p / args.reference:.2f} of the reference, {'inside' if holds else 'OUTSIDE'}"
    print(line)
    print(f"  {algo.getStepsNumber()} levels, {sum(calls)} model runs in {len(calls)} calls of {max(calls)} points at most")
if args.reference is not None:
    print(f"{covered} of {args.seeds} intervals hold the reference {args.reference:.3e}")
