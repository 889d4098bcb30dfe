# Makes tests/data/tpe_parzen.csv: Optuna's own Parzen estimators (those its
# TPESampler fits by default: prior weight 1, magic clip, no endpoints,
# default_weights) on small cases, and their log densities at given points.
# Run with optuna 5.1.0 and numpy installed: python tpe_parzen.py (from tests/data/).
import csv
import numpy as np
from optuna.distributions import CategoricalDistribution, FloatDistribution, IntDistribution
from optuna.samplers._tpe.parzen_estimator import _ParzenEstimator, _ParzenEstimatorParameters
from optuna.samplers._tpe.sampler import default_weights

PARAMS = _ParzenEstimatorParameters(
    prior_weight=1.0, consider_magic_clip=True, consider_endpoints=False,
    weights=default_weights, multivariate=False,
)
rng = np.random.RandomState(7)
CASES = [
    # name, distribution, observations (external values), points to evaluate
    ("uniform", FloatDistribution(-1.0, 3.0), [0.1, 2.5, -0.7], list(np.linspace(-1.0, 2.999, 9))),
    ("uniform-ties", FloatDistribution(0.0, 1.0), [0.3, 0.3, 0.8, 0.3], [0.0, 0.3, 0.31, 0.55, 0.8, 0.99]),
    ("uniform-empty", FloatDistribution(0.0, 2.0), [], [0.0, 0.5, 1.0, 1.9]),
    ("uniform-one", FloatDistribution(0.0, 2.0), [1.7], [0.0, 0.5, 1.7, 1.99]),
    ("log-30", FloatDistribution(1e-4, 1e-2, log=True), list(10 ** rng.uniform(-4, -2, 30)),
     [1e-4, 3e-4, 1e-3, 4e-3, 9.9e-3]),
    ("int", IntDistribution(16, 64), [16, 32, 32, 50], [16, 17, 31, 32, 40, 50, 64]),
    # Ties under unequal weights (over 25 observations) would depend on the order numpy's
    # unstable argsort gives tied values; rlsweep's sort is stable, so ties are tried below 25.
    ("int-ties", IntDistribution(0, 3), list(rng.randint(0, 4, 20)), [0, 1, 2, 3]),
    ("choice", CategoricalDistribution(["a", "b", "c"]), ["a", "c", "c"], ["a", "b", "c"]),
]
with open("tpe_parzen.csv", "w", newline="") as f:
    out = csv.writer(f)
    out.writerow(["case", "kind", "low", "high", "observations", "x", "log_pdf"])
    for name, dist, obs, xs in CASES:
        if isinstance(dist, CategoricalDistribution):
            kind, low, high = "choice", 0, len(dist.choices) - 1
            internal = lambda v: dist.choices.index(v)
        else:
            kind = ("log" if dist.log else "int" if isinstance(dist, IntDistribution) else "uniform")
            low, high = dist.low, dist.high
            internal = lambda v: v
        pe = _ParzenEstimator({"x": np.asarray([internal(v) for v in obs], dtype=float)}, {"x": dist}, PARAMS)
        for x in xs:
            lp = pe.log_pdf({"x": np.asarray([internal(x)], dtype=float)})[0]
            shown = [str(dist.choices.index(v)) if kind == "choice" else repr(float(v)) for v in obs]
            out.writerow([name, kind, repr(float(low)), repr(float(high)), " ".join(shown),
                          repr(float(internal(x))), repr(float(lp))])
