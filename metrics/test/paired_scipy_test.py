#!/usr/bin/env python3
"""Checks metrics/paired.h against SciPy on generated fixtures.

usage: paired_scipy_test.py PAIRED_FIXTURE_TOOL

Generates paired data sets with numpy, runs the C++ functions on them (paired_fixture_tool prints
their results as JSON) and compares each number with an independent computation:
  - exact McNemar p: scipy.stats.binomtest, two-sided, at 1/2;
  - McNemar's minimum detectable difference: the defining equation solved by scipy.optimize.brentq
    with scipy.stats.norm quantiles;
  - Holm: a direct implementation of the definition (below);
  - expanded percentile tail, standard error and minimum detectable difference: the header's
    formulas with scipy.stats.t and scipy.stats.norm;
  - interval: scipy.stats.bootstrap(paired=True, method='percentile') at the expanded level where
    each cluster holds one pair, else a numpy cluster bootstrap; agreement within Monte-Carlo
    tolerance (both sides resample at random);
  - p-value: the bootstrap tail fraction from the same reference resamples.
Exits 77 (ctest's SKIP_RETURN_CODE) when numpy or scipy is missing, 1 on any mismatch.
"""

import json
import math
import os
import subprocess
import sys
import tempfile

try:
    import numpy as np
    import scipy
    from scipy import optimize, stats
except ImportError as error:
    print(f"SKIP: paired_scipy_test needs numpy and scipy ({error}); on Debian: "
          "apt-get install python3-scipy, or configure with -DHORTI_SCIPY_PYTHON=/path/to/python3")
    sys.exit(77)

REFERENCE_RESAMPLES = 40000
failures = []
worst = {}  # check name -> largest deviation in units of its tolerance


def check(name, ours, expected, tolerance):
    """Records a failure unless |ours - expected| <= tolerance (NaN and infinities must match)."""
    if isinstance(ours, float) and (math.isnan(ours) or math.isinf(ours)) or (
            isinstance(expected, float) and (math.isnan(expected) or math.isinf(expected))):
        same = (math.isnan(ours) and math.isnan(expected)) or ours == expected
        if not same:
            failures.append(f"{name}: ours {ours}, expected {expected}")
        return
    deviation = abs(ours - expected)
    kind = name.split(":")[0]
    worst[kind] = max(worst.get(kind, 0.0), deviation / tolerance if tolerance > 0 else 0.0)
    if deviation > tolerance:
        failures.append(f"{name}: ours {ours!r}, expected {expected!r}, "
                        f"off by {deviation:.3g} > {tolerance:.3g}")


def number(v):
    """A JSON number, or one of the tool's strings "nan", "inf", "-inf"."""
    return float(v)


def relative(x, scale=1e-10):
    return scale * max(1.0, abs(x))


# ---- fixtures -------------------------------------------------------------------------------

def make_cases(rng):
    cases = []

    def add(name, metrics, **options):
        cases.append({"name": name, "options": options, "metrics": metrics})

    def singletons(a, b, ids=None):
        ids = range(len(a)) if ids is None else ids
        return [[int(c), float(x), float(y)] for c, x, y in zip(ids, a, b)]

    a = rng.uniform(0, 10, 30)
    add("normal k=30", [singletons(a, a + 0.4 + rng.normal(0, 1, 30))])
    rate = rng.uniform(8, 40, 60)
    add("tool calls A/A k=60", [singletons(rng.poisson(rate), rng.poisson(rate))])
    p = rng.beta(3, 2, 60)
    add("success k=60", [singletons(rng.random(60) < p, rng.random(60) < np.minimum(1, p + 0.15))])
    add("skewed k=12, level 0.9", [singletons(np.zeros(12), rng.exponential(2, 12) - 1.5)],
        level=0.9, alpha=0.1, power=0.9, seed=7)
    add("small k=5", [singletons(np.zeros(5), rng.normal(1, 1, 5))])
    add("k=3 (unbounded)", [singletons(np.zeros(3), np.array([1.0, 2.0, 3.0]))])
    add("large effect (p bound)", [singletons(np.zeros(40), rng.normal(3, 1, 40))])

    # Clusters of unequal size, ids out of order and negative.
    def clustered(k, shift, sizes, ids):
        pairs = []
        for c in range(k):
            task = rng.normal(0, 2)
            for _ in range(sizes[c]):
                base = rng.uniform(0, 20)
                pairs.append([int(ids[c]), base, base + shift + task + rng.normal(0, 1)])
        order = rng.permutation(len(pairs))
        return [pairs[i] for i in order]

    ids = rng.permutation(np.arange(-40, 160, 10))
    add("clustered k=20, 1-4 repeats", [clustered(20, 0.8, rng.integers(1, 5, 20), ids)],
        seed=3)
    add("clustered k=30, 2 repeats", [clustered(30, 0.0, np.full(30, 2), np.arange(30))],
        resamples=20000)
    # Several metrics in one call: two share their clusters, one covers a subset.
    shared = clustered(25, 0.5, np.full(25, 2), np.arange(25))
    other = [[c, x, y + rng.normal(0, 3)] for c, x, y in shared]
    subset = [pair for pair in shared if pair[0] % 5 != 0]
    add("three metrics", [shared, other, subset])
    return cases


# ---- independent computations ---------------------------------------------------------------

def cluster_sums(pairs):
    ids = sorted({p[0] for p in pairs})
    index = {c: i for i, c in enumerate(ids)}
    d = np.zeros(len(ids))
    n = np.zeros(len(ids))
    for c, a, b in pairs:
        d[index[c]] += b - a
        n[index[c]] += 1
    return d, n


def t_quantile(probability, degrees):
    """stats.t.ppf refined by a Newton step on stats.t.cdf: SciPy 1.10's ppf alone leaves errors
    of up to 5e-10 in the cdf (e.g. t.cdf(t.ppf(0.8, 29), 29) - 0.8 = -5.3e-10)."""
    q = stats.t.ppf(probability, degrees)
    return q - (stats.t.cdf(q, degrees) - probability) / stats.t.pdf(q, degrees)


def expanded_tail(k, level):
    return stats.norm.cdf(-math.sqrt(k / (k - 1)) * t_quantile((1 + level) / 2, k - 1))


def reference_replicates(pairs, rng, tail, level):
    """Cluster bootstrap of the difference (numpy), and scipy's bound when clusters are pairs."""
    d, n = cluster_sums(pairs)
    k = len(d)
    draws = rng.integers(0, k, size=(REFERENCE_RESAMPLES, k))
    replicates = d[draws].sum(axis=1) / n[draws].sum(axis=1)
    scipy_bounds = None
    if np.all(n == 1) and tail * REFERENCE_RESAMPLES >= 1:
        a = np.array([p[1] for p in pairs])
        b = np.array([p[2] for p in pairs])
        result = stats.bootstrap((a, b), lambda x, y, axis: np.mean(y - x, axis=axis),
                                 paired=True, vectorized=True, method="percentile",
                                 confidence_level=1 - 2 * tail,
                                 n_resamples=REFERENCE_RESAMPLES, random_state=rng)
        scipy_bounds = (result.confidence_interval.low, result.confidence_interval.high)
    return replicates, scipy_bounds


def check_compare(case, ours_case, rng):
    o = case["options"]
    level = o.get("level", 0.95)
    alpha = o.get("alpha", 0.05)
    power = o.get("power", 0.8)
    resamples = o.get("resamples", 10000)
    for m, (pairs, ours) in enumerate(zip(case["metrics"], ours_case["results"])):
        name = f"{case['name']}, metric {m}"
        d, n = cluster_sums(pairs)
        k, total = len(d), n.sum()
        a = np.array([p[1] for p in pairs])
        b = np.array([p[2] for p in pairs])
        check(f"counts: {name} pairs", ours["pairs"], len(pairs), 0)
        check(f"counts: {name} clusters", ours["clusters"], k, 0)
        check(f"means: {name} mean_a", number(ours["mean_a"]), a.mean(), relative(a.mean(), 1e-12))
        check(f"means: {name} mean_b", number(ours["mean_b"]), b.mean(), relative(b.mean(), 1e-12))
        diff = d.sum() / total
        check(f"means: {name} difference", number(ours["difference"]), diff,
              relative(diff, 1e-12))
        se = k / total * math.sqrt(((d - diff * n) ** 2).sum() / (k * (k - 1)))
        check(f"std_error: {name}", number(ours["std_error"]), se, relative(se))
        mde = (t_quantile(1 - alpha / 2, k - 1) + t_quantile(power, k - 1)) * se
        if se == 0:
            mde = float("nan")
        check(f"min_detectable: {name}", number(ours["min_detectable"]), mde, relative(mde))

        tail = expanded_tail(k, level)
        replicates, scipy_bounds = reference_replicates(pairs, rng, tail, level)
        spread = replicates.std()
        lattice = 1 / total if np.all(np.mod(np.concatenate([a, b]), 1) == 0) else 0
        lo, hi = number(ours["lo"]), number(ours["hi"])
        if tail * resamples < 0.5:
            check(f"interval: {name} lo unbounded", lo, float("-inf"), 0)
            check(f"interval: {name} hi unbounded", hi, float("inf"), 0)
        else:
            # Monte-Carlo error of a ~2% quantile at R = 10,000 is ~0.03 bootstrap SDs.
            tolerance = 0.15 * spread + lattice + 1e-12
            ref_lo, ref_hi = np.quantile(replicates, [tail, 1 - tail])
            worst["interval, in bootstrap SDs"] = max(
                worst.get("interval, in bootstrap SDs", 0.0),
                max(abs(lo - ref_lo), abs(hi - ref_hi)) / spread)
            check(f"interval: {name} lo (numpy cluster bootstrap)", lo, ref_lo, tolerance)
            check(f"interval: {name} hi (numpy cluster bootstrap)", hi, ref_hi, tolerance)
            if scipy_bounds is not None:
                worst["interval vs scipy, in bootstrap SDs"] = max(
                    worst.get("interval vs scipy, in bootstrap SDs", 0.0),
                    max(abs(lo - scipy_bounds[0]), abs(hi - scipy_bounds[1])) / spread)
                check(f"interval: {name} lo (scipy.stats.bootstrap)", lo, scipy_bounds[0], tolerance)
                check(f"interval: {name} hi (scipy.stats.bootstrap)", hi, scipy_bounds[1], tolerance)

        p = number(ours["p_value"])
        scale = math.sqrt((k - 1) / k)
        floor_f = 0.5 / resamples
        if ours["p_is_bound"]:
            expected_p = min(1.0, 2 * stats.t.cdf(stats.norm.ppf(floor_f) * scale, k - 1))
            check(f"p_value: {name} bound", p, expected_p, relative(expected_p))
            far = min((replicates <= 0).mean(), (replicates >= 0).mean())
            check(f"p_value: {name} no reference resample beyond 0", far, 0, 5 / REFERENCE_RESAMPLES)
        else:
            # Our tail fraction, recovered from p by the header's formula, against the reference's.
            ours_f = min(0.5, stats.norm.cdf(t_quantile(p / 2, k - 1) / scale))
            ref_f = min(0.5, (replicates <= 0).mean(), (replicates >= 0).mean())
            f = max(ref_f, floor_f)
            tolerance = 4.5 * math.sqrt(f * (1 - f) * (1 / resamples + 1 / REFERENCE_RESAMPLES))
            check(f"p_tail: {name} tail fraction", ours_f, ref_f, tolerance + 1 / resamples)
        excludes = lo > 0 or hi < 0
        if (p < 1 - level) != excludes:
            failures.append(f"agreement: {name}: p = {p} but interval [{lo}, {hi}]")


def holm(p_values):
    """Holm's adjusted p-values by the definition: adjusted p_(i) = max_{j<=i} min(1, (m-j+1) p_(j))."""
    tested = [i for i, p in enumerate(p_values) if not math.isnan(p)]
    ranked = sorted(tested, key=lambda i: (p_values[i], i))
    m = len(ranked)
    out = [float("nan")] * len(p_values)
    for position, i in enumerate(ranked):
        out[i] = max(min(1.0, (m - j) * p_values[ranked[j]]) for j in range(position + 1))
    return out


def mcnemar_mde(pairs, discordant, alpha, power):
    za = stats.norm.ppf(1 - alpha / 2)
    zb = stats.norm.ppf(power)
    psi = discordant / pairs
    g = lambda delta: delta * math.sqrt(pairs) - za * math.sqrt(psi) - zb * math.sqrt(
        max(0.0, psi - delta * delta))
    if discordant == 0 or g(psi) < 0:
        return float("nan")
    return optimize.brentq(g, 0, psi, xtol=1e-15, rtol=1e-14)


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    rng = np.random.default_rng(20240611)
    cases = {
        "compare": make_cases(rng),
        "mcnemar": [[0, 0], [1, 0], [3, 3], [0, 5], [10, 2], [2, 10], [7, 19], [40, 61],
                    [500, 531], [0, 40], [1200, 1100]]
                   + [[int(x), int(y)] for x, y in rng.integers(0, 60, size=(20, 2))],
        "mcnemar_mde": [[60, 0, 0.05, 0.8], [60, 3, 0.05, 0.8], [60, 4, 0.05, 0.8],
                        [60, 24, 0.05, 0.8], [60, 24, 0.01, 0.9], [200, 37, 0.05, 0.5],
                        [1000, 400, 0.1, 0.95], [40, 40, 0.05, 0.8]],
        "holm": [[0.01, 0.04, 0.03, 0.005], [0.5, "nan", 0.2, 1.0], [], [0.02, 0.02, 0.02],
                 list(rng.uniform(0, 0.2, 30)), list(rng.beta(0.3, 1, 140))],
        "tail": [[k, level] for k in (2, 3, 4, 10, 60, 1000) for level in (0.9, 0.95, 0.99)],
    }
    with tempfile.TemporaryDirectory() as scratch:
        path = os.path.join(scratch, "cases.json")
        with open(path, "w") as f:
            json.dump(cases, f)
        run = subprocess.run([sys.argv[1], path], capture_output=True, text=True)
    if run.returncode != 0:
        print(f"FAIL: {sys.argv[1]} exited {run.returncode}: {run.stderr}")
        return 1
    ours = json.loads(run.stdout)

    for case, ours_case in zip(cases["compare"], ours["compare"]):
        check_compare(case, ours_case, rng)
    for (x, y), p in zip(cases["mcnemar"], ours["mcnemar"]):
        expected = 1.0 if x + y == 0 else stats.binomtest(x, x + y, 0.5).pvalue
        check(f"mcnemar: {x} vs {y}", number(p), expected, relative(expected, 1e-9))
    for args, value in zip(cases["mcnemar_mde"], ours["mcnemar_mde"]):
        expected = mcnemar_mde(*args)
        check(f"mcnemar_mde: {args}", number(value), expected, relative(expected, 1e-9))
    for p_values, adjusted in zip(cases["holm"], ours["holm"]):
        p_values = [number(p) for p in p_values]
        for i, (value, expected) in enumerate(zip(adjusted, holm(p_values))):
            check(f"holm: family of {len(p_values)}, p[{i}]", number(value), expected, 1e-15)
    for (k, level), value in zip(cases["tail"], ours["tail"]):
        expected = expanded_tail(k, level)
        check(f"tail: k={k}, level {level}", number(value), expected, relative(expected, 1e-9))

    print(f"SciPy {scipy.__version__}, numpy {np.__version__}: largest deviation / tolerance per "
          "check (intervals also in bootstrap standard deviations)")
    for kind in sorted(worst):
        print(f"  {kind:36s} {worst[kind]:.3f}")
    if failures:
        print(f"FAIL: {len(failures)} mismatches:")
        for f in failures:
            print("  " + f)
        return 1
    print(f"PASS: {len(cases['compare'])} bootstrap cases, {len(cases['mcnemar'])} McNemar, "
          f"{len(cases['mcnemar_mde'])} McNemar MDE, {len(cases['holm'])} Holm families, "
          f"{len(cases['tail'])} tails")
    return 0


if __name__ == "__main__":
    sys.exit(main())
