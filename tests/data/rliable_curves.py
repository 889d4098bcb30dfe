# Makes tests/data/rliable_curves.csv and prints rliable 1.2.0's interval estimates on it (the expected
# values in tests/robust_stats.rs). Run with rliable 1.2.0 and pandas < 3 installed: python rliable_curves.py
import numpy as np, json
from rliable import library as rly, metrics
rng = np.random.default_rng(7)
# Two algorithms, 10 runs, 2 tasks, 6 test phases: test-phase means on each task's raw scale.
phases = [4, 8, 12, 16, 20, 24]
lo = {"Pendulum-v0": -1600.0, "MountainCarContinuous-v0": -100.0}
hi = {"Pendulum-v0": -150.0, "MountainCarContinuous-v0": 95.0}
rows = []
raw = {}
for algo, speed in [("fast", 0.35), ("slow", 0.15)]:
    m = np.zeros((10, 2, len(phases)))
    for t, task in enumerate(lo):
        for r in range(10):
            for p, ph in enumerate(phases):
                frac = 1 - np.exp(-speed * ph / 4 * (0.6 + 0.8 * rng.random()))
                v = lo[task] + (hi[task] - lo[task]) * frac + rng.normal(0, 0.08) * (hi[task] - lo[task])
                m[r, t, p] = round(v, 3)
                rows.append(f"{algo},{r},{task},{ph},{float(m[r,t,p])!r}")
    raw[algo] = m
open("rliable_curves.csv", "w").write("algorithm,run,env,episode,test_mean\n" + "\n".join(rows) + "\n")
norm = {a: np.stack([(m[:, t, :] - lo[k]) / (hi[k] - lo[k]) for t, k in enumerate(lo)], axis=1) for a, m in raw.items()}
out = {}
# IQM sample-efficiency curve on Pendulum alone (raw scores), as the report draws per configuration.
for a, m in raw.items():
    s = {a: m[:, 0:1, :]}
    f = lambda x: np.array([metrics.aggregate_iqm(x[..., p]) for p in range(x.shape[-1])])
    pt, ci = rly.get_interval_estimates(s, f, reps=50000)
    out[f"curve_{a}"] = {"iqm": pt[a].tolist(), "low": ci[a][0].tolist(), "high": ci[a][1].tolist()}
# Final (last phase) aggregates over both tasks, normalized, stratified bootstrap.
fin = {a: n[:, :, -1] for a, n in norm.items()}
agg = lambda x: np.array([metrics.aggregate_median(x), metrics.aggregate_iqm(x), metrics.aggregate_mean(x), metrics.aggregate_optimality_gap(x)])
pt, ci = rly.get_interval_estimates(fin, agg, reps=50000)
for a in fin:
    out[f"final_{a}"] = {"point": pt[a].tolist(), "low": ci[a][0].tolist(), "high": ci[a][1].tolist()}
print(json.dumps(out, indent=1))
