#!/usr/bin/env python3
"""Independent reference values for `diffsweep compare`'s statistics.

Called by tests/compare_scipy.rs: reads a JSON file of cases (argv[1]) and
writes the reference results as JSON (argv[2]). Every statistic comes from
scipy.stats / numpy except Holm's adjustment and Cliff's delta, which scipy
does not have: those are written out here directly from their definitions
(Holm 1979; Cliff 1993, the O(n^2) double loop), independently of the Rust
code. The method of each test (exact or normal approximation) is passed
explicitly, so scipy's version-dependent defaults do not matter.
"""

import json
import sys

import numpy as np
from scipy import stats


def holm(p):
    """Holm's step-down adjusted p-values, NaN entries outside the family."""
    idx = [i for i, v in enumerate(p) if v == v]
    idx.sort(key=lambda i: p[i])
    m = len(idx)
    out = [float("nan")] * len(p)
    running = 0.0
    for rank, i in enumerate(idx):
        running = max(running, min(1.0, (m - rank) * p[i]))
        out[i] = running
    return out


def cliffs_delta(x, y):
    gt = sum(1 for a in x for b in y if a > b)
    lt = sum(1 for a in x for b in y if a < b)
    return (gt - lt) / (len(x) * len(y))


def t_test(r, confidence):
    """A scipy t-test result: statistic, degrees of freedom, p-value and CI."""
    ci = r.confidence_interval(confidence_level=confidence)
    return {
        "t": float(r.statistic),
        "df": float(r.df),
        "p_value": float(r.pvalue),
        "ci": [float(ci.low), float(ci.high)],
    }


def nan_to_none(v):
    """JSON has no NaN: write null (the Rust side reads null as NaN)."""
    if isinstance(v, float) and v != v:
        return None
    if isinstance(v, list):
        return [nan_to_none(x) for x in v]
    if isinstance(v, dict):
        return {k: nan_to_none(x) for k, x in v.items()}
    return v


def main():
    with open(sys.argv[1]) as f:
        cases = json.load(f)
    out = {"scipy_version": __import__("scipy").__version__, "numpy_version": np.__version__}

    out["summary"] = []
    for c in cases["summary"]:
        x = np.asarray(c["x"], dtype=float)
        out["summary"].append(
            {
                "mean": float(np.mean(x)),
                "sd": float(np.std(x, ddof=1)) if len(x) > 1 else float("nan"),
                "quantiles": [float(q) for q in np.quantile(x, c["p"], method="linear")],
            }
        )

    out["wilcoxon"] = []
    for c in cases["wilcoxon"]:
        method = "exact" if c["method"] == "exact" else "approx"
        r = stats.wilcoxon(
            c["d"], zero_method="wilcox", correction=False, alternative="two-sided", method=method
        )
        out["wilcoxon"].append({"statistic": float(r.statistic), "p_value": float(r.pvalue)})

    out["mann_whitney"] = []
    for c in cases["mann_whitney"]:
        method = "exact" if c["method"] == "exact" else "asymptotic"
        r = stats.mannwhitneyu(
            c["x"], c["y"], use_continuity=True, alternative="two-sided", method=method
        )
        out["mann_whitney"].append({"u1": float(r.statistic), "p_value": float(r.pvalue)})

    out["welch"] = [
        t_test(stats.ttest_ind(c["x"], c["y"], equal_var=False), c["confidence"])
        for c in cases["welch"]
    ]
    out["one_sample_t"] = [
        t_test(stats.ttest_1samp(c["d"], 0.0), c["confidence"])
        for c in cases["one_sample_t"]
    ]

    out["wilson"] = []
    for c in cases["wilson"]:
        ci = stats.binomtest(c["k"], c["n"]).proportion_ci(
            confidence_level=c["confidence"], method="wilson"
        )
        out["wilson"].append([float(ci.low), float(ci.high)])

    out["t_critical"] = [
        float(stats.t.ppf(1.0 - c["alpha"] / 2.0, c["df"])) for c in cases["t_critical"]
    ]
    out["normal_quantile"] = [float(stats.norm.ppf(p)) for p in cases["normal_quantile"]]
    out["holm"] = [
        holm([float("nan") if v is None else v for v in fam]) for fam in cases["holm"]
    ]
    out["cliffs_delta"] = [cliffs_delta(c["x"], c["y"]) for c in cases["cliffs_delta"]]

    with open(sys.argv[2], "w") as f:
        json.dump(nan_to_none(out), f, allow_nan=False)


if __name__ == "__main__":
    main()
