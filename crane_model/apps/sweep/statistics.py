"""Statistics over the seeds of one sea state: a characteristic value of the per-lift peak (e.g. the
peak eta of each lift) with one-sided confidence bounds, and event probabilities with Clopper-Pearson
bounds.

Characteristic value (:func:`characteristic_value`)
    The peaks ``x_1 .. x_n`` (one per lift; NaN left out) are taken as a sample of a Gumbel (type I
    largest extreme value) distribution ``F(x) = exp(-exp(-(x - mu) / beta))``, fitted by maximum
    likelihood (``scipy.stats.gumbel_r.fit``: ``beta`` solves ``beta = mean(x) - sum(x w) / sum(w)``,
    ``w = exp(-x / beta)``, and ``mu = -beta ln(mean(exp(-x / beta)))``).  The characteristic value is
    the fitted quantile ``x_q = mu + beta z_q``, ``z_q = -ln(-ln q)`` (q = ``characteristic_quantile``:
    a lift exceeds ``x_q`` with probability ``1 - q``); the MPM is the fitted mode ``mu``.

    Its one-sided confidence bounds come from a **parametric bootstrap of the pivot**
    ``T = (x_q_hat - x_q) / beta_hat``.  The Gumbel is a location-scale family and the MLE is
    equivariant, so ``T``'s distribution depends on ``n`` (and q) only, not on ``mu`` and ``beta``: it is
    simulated once per ``(n, q)`` from ``B = 10000`` samples of ``n`` standard Gumbel values, each fitted
    by the same MLE (vectorised, :func:`gumbel_fit_many`, equal to scipy's fit), with a FIXED random
    generator seeded from ``(n, q, confidence)`` (:func:`pivot_quantiles`): the same data give the same
    bounds in any process.  With ``t_a`` the ``a`` quantile of ``T``,

    * upper bound at confidence ``c``: ``U = x_q_hat - t_(1-c) beta_hat``, ``P(x_q <= U) = c``;
    * lower bound at confidence ``c``: ``L = x_q_hat - t_c beta_hat``,     ``P(x_q >= L) = c``.

    The coverage is exact for Gumbel data at every ``n`` up to the Monte Carlo error of ``t_a`` (with
    B = 10000 the coverage is within about +/-0.006 of ``c``, two standard errors
    ``sqrt(c (1 - c) / B)``), where a chi-square profile-likelihood bound is only asymptotic.  Fewer than
    two finite peaks, or peaks without spread, give NaN bounds (undecided).

Event probabilities (:func:`clopper_pearson`)
    ``k`` events in ``n`` lifts; one-sided Clopper-Pearson (exact binomial) bounds at confidence ``c``:
    upper ``B^-1(c; k + 1, n - k)`` (1 when ``k = n``), lower ``B^-1(1 - c; k, n - k + 1)`` (0 when
    ``k = 0``), ``B^-1`` the beta distribution's quantile (Clopper & Pearson 1934; scipy.stats.binomtest's
    ``proportion_ci(method="exact")`` with ``alternative="less"`` / ``"greater"``).  0 events in n lifts
    bound the probability by ``1 - (1 - c)^(1/n)``: at c = 0.9, 0.1 needs n >= 22 lifts without an event.

scipy (the ``sweep`` extra) is imported inside the functions.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable

import numpy as np

__all__ = ["BOOTSTRAP_SAMPLES", "characteristic_value", "clopper_pearson", "gumbel_fit", "gumbel_fit_many",
           "gumbel_quantile", "lifts_to_pass", "pivot_quantiles", "probability"]

BOOTSTRAP_SAMPLES = 10000  # B: the coverage's Monte Carlo error is sqrt(c (1 - c) / B) = 0.003 at c = 0.9
_CHUNK = 2_000_000  # values per vectorised fit (memory: 16 MB a block)


def gumbel_quantile(mu: float, beta: float, q: float) -> float:
    """The ``q`` quantile of Gumbel(mu, beta): ``mu - beta ln(-ln q)``."""
    return mu - beta * math.log(-math.log(q))


def gumbel_fit(peaks: Iterable[float]) -> tuple[float, float]:
    """Maximum-likelihood ``(mu, beta)`` of a Gumbel (largest) distribution, ``scipy.stats.gumbel_r.fit``;
    NaN for fewer than two finite values or values without spread."""
    x = _finite(peaks)
    if x.size < 2 or not np.ptp(x) > 0:
        return math.nan, math.nan
    from scipy.stats import gumbel_r  # the `sweep` extra

    mu, beta = gumbel_r.fit(x)
    return float(mu), float(beta)


def gumbel_fit_many(samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The Gumbel MLE of every row of ``samples`` (shape (m, n), n >= 2, each row with spread) at once.

    Each row is standardised (z = (x - mean) / sd; the MLE is equivariant), then ``b`` solves
    ``g(b) = b + sum(z w) / sum(w) = 0``, ``w = exp(-z / b)``: ``g`` rises (``g' = 1 + var_w(z) / b^2``)
    from ``min z < 0`` at ``b -> 0`` and ``g(-min z) >= 0``, so the root is bracketed in ``(0, -min z]``
    and found by Newton steps that fall back to bisection when they leave the bracket."""
    x = np.asarray(samples, dtype=float)
    mean = x.mean(axis=1, keepdims=True)
    sd = x.std(axis=1, keepdims=True)
    z = (x - mean) / sd
    lo = np.zeros(z.shape[0])
    hi = -z.min(axis=1)
    b = np.clip(np.full(z.shape[0], math.sqrt(6.0) / math.pi), 0.5 * hi, hi)  # the moment estimate
    zmin = z.min(axis=1, keepdims=True)
    for _ in range(100):
        w = np.exp(-(z - zmin) / b[:, None])  # shifted by min z: no overflow; the shift cancels in wavg
        sw = w.sum(axis=1)
        m1 = (z * w).sum(axis=1) / sw
        m2 = (z * z * w).sum(axis=1) / sw
        g = b + m1
        lo = np.where(g < 0, b, lo)
        hi = np.where(g > 0, b, hi)
        step = g / (1.0 + (m2 - m1 * m1) / (b * b))
        new = b - step
        outside = (new <= lo) | (new >= hi)
        new = np.where(outside, 0.5 * (lo + hi), new)
        done = np.abs(new - b) <= 1e-13 * np.maximum(b, 1.0)
        b = new
        if done.all():
            break
    n = z.shape[1]
    # mu_z = -b ln(mean(exp(-z / b))), written with the shift by min z
    w = np.exp(-(z - zmin) / b[:, None])
    mu_z = zmin[:, 0] - b * np.log(w.sum(axis=1) / n)
    return mean[:, 0] + sd[:, 0] * mu_z, sd[:, 0] * b


@functools.lru_cache(maxsize=256)
def pivot_quantiles(n: int, quantile: float, confidence: float,
                    samples: int = BOOTSTRAP_SAMPLES) -> tuple[float, float]:
    """``(t_(1-c), t_c)``: the ``1 - confidence`` and ``confidence`` quantiles of the pivot
    ``T = (x_q_hat - x_q) / beta_hat`` for Gumbel samples of size ``n`` (module docstring), from
    ``samples`` standard Gumbel samples drawn with a generator seeded by ``(n, quantile, confidence)``."""
    rng = np.random.default_rng([22, n, round(quantile * 1e9), round(confidence * 1e9)])
    z_q = -math.log(-math.log(quantile))
    rows = max(1, _CHUNK // n)
    pivots = []
    left = samples
    while left > 0:
        m = min(rows, left)
        z = rng.gumbel(0.0, 1.0, size=(m, n))
        mu, beta = gumbel_fit_many(z)
        pivots.append((mu + beta * z_q - z_q) / beta)
        left -= m
    t = np.concatenate(pivots)
    low, high = np.quantile(t, [1.0 - confidence, confidence])
    return float(low), float(high)


def characteristic_value(peaks: Iterable[float], quantile: float = 0.9, confidence: float = 0.9) -> dict[str, float]:
    """The Gumbel MLE fit of the peaks, its ``quantile`` and that quantile's one-sided bounds at
    ``confidence`` (module docstring): ``n``, ``mean``, ``max``, ``mu``, ``beta``, ``mpm`` (= mu),
    ``value``, ``upper``, ``lower``.  NaN where the sample cannot give them (n < 2, no spread)."""
    x = _finite(peaks)
    nan = math.nan
    out = {"n": int(x.size), "mean": nan, "max": nan, "mu": nan, "beta": nan, "mpm": nan, "value": nan,
           "upper": nan, "lower": nan}
    if x.size == 0:
        return out
    out.update(mean=float(x.mean()), max=float(x.max()))
    mu, beta = gumbel_fit(x)
    if not math.isfinite(beta):
        return out
    value = gumbel_quantile(mu, beta, quantile)
    t_low, t_high = pivot_quantiles(int(x.size), float(quantile), float(confidence))
    out.update(mu=mu, beta=beta, mpm=mu, value=value, upper=value - t_low * beta, lower=value - t_high * beta)
    return out


def clopper_pearson(k: int, n: int, confidence: float = 0.9) -> tuple[float, float]:
    """One-sided Clopper-Pearson ``(lower, upper)`` bounds at ``confidence`` on a probability seen ``k``
    times in ``n`` trials (each bound one-sided at ``confidence``); ``(nan, nan)`` for ``n = 0``."""
    if n <= 0:
        return math.nan, math.nan
    from scipy.stats import beta  # the `sweep` extra

    upper = 1.0 if k >= n else float(beta.ppf(confidence, k + 1, n - k))
    lower = 0.0 if k <= 0 else float(beta.ppf(1.0 - confidence, k, n - k + 1))
    return lower, upper


def lifts_to_pass(confidence: float, max_probability: float) -> int:
    """The fewest lifts without an event whose Clopper-Pearson upper bound at ``confidence`` is at most
    ``max_probability``: ``1 - (1 - c)^(1/n) <= p`` gives ``n >= ln(1 - c) / ln(1 - p)`` (22 at 0.9 and
    0.1).  A cell needs at least this many seeds before an event gate can pass."""
    n = math.log(1.0 - confidence) / math.log(1.0 - max_probability)
    return max(1, math.ceil(n - 1e-9))  # the 1e-9: an exact integer ratio is not rounded up by its last bit


def probability(flags: Iterable[object]) -> float:
    """The fraction of seeds where the event happened: ``flags`` one per seed, true (or a count > 0)
    when it did; NaN for no seeds."""
    f = [bool(v) and not (isinstance(v, float) and math.isnan(v)) for v in flags]
    return sum(f) / len(f) if f else math.nan


def _finite(values: Iterable[float]) -> np.ndarray:
    x = np.asarray([math.nan if v is None else v for v in values], dtype=float).reshape(-1)
    return x[np.isfinite(x)]
