"""Statistics over seeds: the Gumbel MLE against scipy's own fit, the characteristic value's bounds
against their coverage on samples of a known Gumbel, Clopper-Pearson against scipy.stats.binomtest."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import binomtest, gumbel_r

from crane_model.apps.sweep.statistics import (
    characteristic_value,
    clopper_pearson,
    gumbel_fit,
    gumbel_fit_many,
    gumbel_quantile,
    lifts_to_pass,
    pivot_quantiles,
    probability,
)

Z90 = -math.log(-math.log(0.9))  # the standard Gumbel's 90 % value, 2.2504


def test_the_fit_is_scipys_maximum_likelihood_fit():
    """The cell's fit is scipy's; the vectorised fit the bootstrap uses equals it (both solve the same
    likelihood equation to machine precision: 1e-9 relative leaves room for scipy's root tolerance)."""
    rng = np.random.default_rng(7)
    samples = rng.gumbel(1.4, 0.12, size=(40, 9))
    mu, beta = gumbel_fit_many(samples)
    for i, x in enumerate(samples):
        ref = gumbel_r.fit(x)
        assert gumbel_fit(x) == pytest.approx(ref, rel=1e-12)
        assert (mu[i], beta[i]) == pytest.approx(ref, rel=1e-9)


def test_the_mpm_is_the_fitted_mode_not_the_moment_estimate():
    """Regression (defect 2): the MPM was the method-of-moments mu; it is now the MLE's mu.  On this
    right-skewed sample the two differ by more than 1e-3, the MLE's equals scipy's."""
    x = [1.21, 1.25, 1.27, 1.30, 1.33, 1.38, 1.52, 1.906]
    stats = characteristic_value(x)
    moments_mu = np.mean(x) - 0.5772156649 * np.std(x, ddof=1) * math.sqrt(6) / math.pi
    assert stats["mpm"] == pytest.approx(gumbel_r.fit(x)[0], rel=1e-12)
    assert abs(stats["mpm"] - moments_mu) > 1e-3
    assert stats["value"] == pytest.approx(gumbel_quantile(*gumbel_r.fit(x), 0.9), rel=1e-12)
    assert stats["max"] == 1.906 and stats["mean"] == pytest.approx(np.mean(x))
    assert stats["lower"] < stats["value"] < stats["upper"]


def test_the_bounds_cover_the_true_quantile_at_their_confidence():
    """2000 samples each of n = 6 and n = 25 from Gumbel(1.3, 0.1): the upper bound at confidence 0.9
    must lie above the true 90 % value in 90 % of them, the lower bound below it in 90 %.  The count of
    covering samples is binomial(2000, 0.9) (sd 13.4 = 0.0067 of 2000); the bootstrap's own Monte Carlo
    error adds sd sqrt(0.09 / 10000) = 0.003; a tolerance of 0.03 is 4 combined sd (a false alarm
    about 1 in 10^4 per check).  A moment or MPM gate would cover the 90 % value far less often."""
    rng = np.random.default_rng(20261222)
    mu, beta = 1.3, 0.1
    truth = mu + beta * Z90
    for n in (6, 25):
        x = rng.gumbel(mu, beta, size=(2000, n))
        m, b = gumbel_fit_many(x)
        t_low, t_high = pivot_quantiles(n, 0.9, 0.9)
        value = m + b * Z90
        assert np.mean(value - t_low * b >= truth) == pytest.approx(0.9, abs=0.03)
        assert np.mean(value - t_high * b <= truth) == pytest.approx(0.9, abs=0.03)
        assert np.mean(m >= truth) < 0.1  # the MPM: almost never above the 90 % value
    # the bounds that characteristic_value gives are those of the same pivot
    one = characteristic_value(x[0], 0.9, 0.9)
    assert one["upper"] == pytest.approx(one["value"] - pivot_quantiles(25, 0.9, 0.9)[0] * one["beta"], rel=1e-12)


def test_the_bounds_are_deterministic():
    pivot_quantiles.cache_clear()
    first = pivot_quantiles(12, 0.9, 0.9)
    pivot_quantiles.cache_clear()
    assert pivot_quantiles(12, 0.9, 0.9) == first
    x = list(np.random.default_rng(3).gumbel(1.2, 0.1, 12))
    assert characteristic_value(x) == characteristic_value(list(x))


def test_degenerate_samples_give_no_bound():
    assert math.isnan(characteristic_value([])["mean"])
    one = characteristic_value([1.3, math.nan])
    assert one["n"] == 1 and one["mean"] == one["max"] == 1.3 and math.isnan(one["upper"])
    flat = characteristic_value([1.3, 1.3, 1.3])
    assert math.isnan(flat["upper"]) and math.isnan(flat["lower"])


@pytest.mark.parametrize(("k", "n"), [(0, 4), (0, 20), (1, 10), (3, 25), (10, 10), (7, 200)])
@pytest.mark.parametrize("confidence", [0.9, 0.95])
def test_clopper_pearson_equals_scipys_exact_interval(k, n, confidence):
    lower, upper = clopper_pearson(k, n, confidence)
    ref_upper = binomtest(k, n, alternative="less").proportion_ci(confidence, method="exact").high
    ref_lower = binomtest(k, n, alternative="greater").proportion_ci(confidence, method="exact").low
    assert upper == pytest.approx(ref_upper, rel=1e-9, abs=1e-12)
    assert lower == pytest.approx(ref_lower, rel=1e-9, abs=1e-12)


def test_no_event_in_a_few_seeds_is_no_proof():
    """The issue's numbers (defect 3): 0 of 4 allows up to 53 %, 0 of 20 up to 14 % (one-sided 95 %);
    closed form 1 - 0.05^(1/n)."""
    assert clopper_pearson(0, 4, 0.95)[1] == pytest.approx(1 - 0.05 ** 0.25, rel=1e-9)
    assert round(clopper_pearson(0, 4, 0.95)[1], 2) == 0.53
    assert round(clopper_pearson(0, 20, 0.95)[1], 2) == 0.14
    assert all(math.isnan(v) for v in clopper_pearson(0, 0))


@pytest.mark.parametrize(("confidence", "p", "expected"), [(0.9, 0.1, 22), (0.9, 0.05, 45), (0.95, 0.1, 29),
                                                            (0.99, 0.5, 7)])
def test_the_fewest_lifts_that_can_pass_an_event_gate(confidence, p, expected):
    """Against the Clopper-Pearson bound itself: n passes, n - 1 does not."""
    n = lifts_to_pass(confidence, p)
    assert n == expected
    assert clopper_pearson(0, n, confidence)[1] <= p < clopper_pearson(0, n - 1, confidence)[1]


def test_probability():
    assert probability([True, False, False, True]) == 0.5
    assert probability([0, 2, 1, 0, 0]) == pytest.approx(0.4)  # counts: > 0 is the event
    assert math.isnan(probability([]))
