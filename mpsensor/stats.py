r"""Interval estimates of rates and the exact McNemar test (layer 0).

The statistics a referee asks of a Monte Carlo study of Theorem 4.1: a rate
with its confidence interval (:func:`proportion`), a quantile with its
distribution-free interval (:func:`quantile_interval`) and the exact McNemar
test of paired outcomes (:func:`mcnemar_exact`; e.g. the same seeds at
:math:`N_{\min} - 1` and :math:`N_{\min}` sensors).  Both intervals of a
rate come from :func:`scipy.stats.binomtest`; the tests check them against:

- **Wilson** (E. B. Wilson, JASA 22, 1927; Agresti & Coull, Am. Stat. 52,
  1998), :math:`\hat p = x/n`, :math:`z = \Phi^{-1}(1 - \alpha/2)`:

  .. math::
      \frac{\hat p + \frac{z^2}{2n} \pm z\sqrt{\frac{\hat p(1-\hat p)}{n}
      + \frac{z^2}{4n^2}}}{1 + z^2/n};

  for :math:`x = 0` the upper end is :math:`z^2 / (n + z^2)`.
- **Clopper-Pearson** (Biometrika 26, 1934): the quantiles of Beta
  distributions, :math:`[B(\alpha/2; x, n-x+1),\ B(1-\alpha/2; x+1, n-x)]`;
  for :math:`x = 0` the upper end is :math:`1 - (\alpha/2)^{1/n}`, for
  :math:`x = n` the lower end is :math:`(\alpha/2)^{1/n}`.
- **Quantile, distribution-free** (order statistics; e.g. Conover,
  *Practical Nonparametric Statistics*, 3rd ed., 1999, sec. 3.2): with
  :math:`B \sim \mathrm{Bin}(n, q)`, :math:`[x_{(r)}, x_{(s)}]` covers the
  :math:`q`-quantile with probability :math:`P(r \le B < s)`; :math:`r - 1`
  is the largest :math:`j` with :math:`P(B \le j) \le \alpha/2`,
  :math:`s - 1` the smallest with :math:`P(B \le j) \ge 1 - \alpha/2`
  (for :math:`n = 10`, :math:`q = 1/2`: :math:`[x_{(2)}, x_{(9)}]`,
  coverage 0.9785).  Infinite values (a game that never ended) are
  allowed: they are the largest.
- **Exact McNemar** (McNemar, Psychometrika 12, 1947; the exact form e.g. in
  Fagerland, Lydersen & Laake, BMC Med. Res. Methodol. 13, 2013): with
  :math:`b` pairs that fail under A and succeed under B and :math:`c` the
  other way round, under :math:`H_0` :math:`b \sim \mathrm{Bin}(b + c, 1/2)`;
  the two-sided p-value is :math:`\min\{1, 2 P(X \le \min(b, c))\}`
  (1 when :math:`b + c = 0`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from scipy import stats as _scipy_stats

from mpsensor._validation import (
    as_float_array,
    check_choice,
    check_int,
    check_real,
    fail,
    is_sequence,
)

__all__ = [
    "MAX_TRIALS",
    "IntervalMethod",
    "McNemarResult",
    "Proportion",
    "QuantileInterval",
    "clustered_proportion",
    "mcnemar_exact",
    "proportion",
    "quantile_interval",
]


class IntervalMethod(StrEnum):
    """Confidence intervals of a binomial proportion."""

    WILSON = "wilson"
    """Wilson's score interval (default)."""
    CLOPPER_PEARSON = "clopper_pearson"
    """The Clopper-Pearson ("exact") interval: never below the nominal level."""


#: Largest number of trials :func:`proportion` accepts (a bound on its work).
MAX_TRIALS = 10**12

#: scipy's name of each method (:meth:`scipy.stats._result_classes.BinomTestResult.proportion_ci`).
_SCIPY_METHOD = {IntervalMethod.WILSON: "wilson", IntervalMethod.CLOPPER_PEARSON: "exact"}


@dataclass(frozen=True)
class Proportion:
    """A rate with its confidence interval.

    Attributes
    ----------
    successes, trials : int
        :math:`x` and :math:`n`.
    rate : float or None
        :math:`x / n` (None when ``trials == 0``).
    low, high : float or None
        The interval (None when ``trials == 0``); ``low <= rate <= high``.
    confidence : float
        E.g. 0.95.
    method : IntervalMethod
    clusters : int or None
        The clusters the trials come in (:func:`clustered_proportion`), whose
        interval counts them; None for independent trials.
    effective_trials : float or None
        The effective sample size :math:`n_{eff}` the clustered interval is
        computed at (:math:`\\le` ``trials``); None for independent trials.
    """

    successes: int
    trials: int
    rate: float | None
    low: float | None
    high: float | None
    confidence: float
    method: IntervalMethod
    clusters: int | None = None
    effective_trials: float | None = None

    def to_dict(self) -> dict[str, object]:
        """Field name -> value (``method`` as its string; the cluster fields
        only when set)."""
        out: dict[str, object] = {
            "successes": self.successes,
            "trials": self.trials,
            "rate": self.rate,
            "low": self.low,
            "high": self.high,
            "confidence": self.confidence,
            "method": str(self.method),
        }
        if self.clusters is not None:
            out["clusters"] = self.clusters
            out["effective_trials"] = self.effective_trials
        return out

    def interval_text(self, digits: int = 3) -> str:
        """``"0.97 [0.95, 0.98]"``; ``"-"`` without trials."""
        if self.rate is None or self.low is None or self.high is None:
            return "-"
        f = f"{{:.{digits}g}}"
        return f"{f.format(self.rate)} [{f.format(self.low)}, {f.format(self.high)}]"

    def text(self, digits: int = 3) -> str:
        """``"0.97 [0.95, 0.98] (291/300)"``; ``"- (0/0)"`` without trials;
        clustered: ``"0.97 [0.94, 0.99] (291/300 in 30 clusters)"``."""
        where = "" if self.clusters is None else f" in {self.clusters} clusters"
        return f"{self.interval_text(digits)} ({self.successes}/{self.trials}{where})"


def _check_confidence(confidence: float) -> float:
    confidence = check_real("confidence", confidence)
    if not 0.0 < confidence < 1.0:
        fail("confidence", "must be in (0, 1)", confidence)
    return confidence


def proportion(
    successes: int,
    trials: int,
    *,
    confidence: float = 0.95,
    method: IntervalMethod | str = IntervalMethod.WILSON,
) -> Proportion:
    """The rate ``successes / trials`` with its two-sided confidence interval.

    Parameters
    ----------
    successes : int
        ``0 <= successes <= trials``.
    trials : int
        ``>= 0`` (0 gives a rate and interval of None).
    confidence : float
        In (0, 1).
    method : IntervalMethod or {"wilson", "clopper_pearson"}

    Returns
    -------
    Proportion

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming the bad argument.

    Examples
    --------
    >>> p = proportion(0, 300)
    >>> p.rate, p.low, round(p.high, 5)      # z^2 / (n + z^2)
    (0.0, 0.0, 0.01264)
    >>> round(proportion(300, 300, method="clopper_pearson").low, 5)  # 0.025 ** (1/300)
    0.98778
    """
    trials = check_int("trials", trials, minimum=0, maximum=MAX_TRIALS)
    successes = check_int("successes", successes, minimum=0, maximum=max(trials, 0))
    confidence = _check_confidence(confidence)
    method = check_choice("method", method, IntervalMethod)
    if trials == 0:
        return Proportion(successes, trials, None, None, None, confidence, method)
    ci = _scipy_stats.binomtest(successes, trials).proportion_ci(
        confidence_level=confidence, method=_SCIPY_METHOD[method]
    )
    rate = successes / trials
    # scipy's Wilson ends can miss the rate by a rounding error at x = 0 or n
    low, high = min(float(ci.low), rate), max(float(ci.high), rate)
    return Proportion(successes, trials, rate, max(low, 0.0), min(high, 1.0), confidence, method)


def _clusters(name: str, value: object) -> np.ndarray:
    if not is_sequence(value):
        fail(name, "must be a sequence of counts, one per cluster", value)
    out = []
    for x in value:  # type: ignore[union-attr]
        out.append(check_int(name, x, minimum=0, maximum=MAX_TRIALS))
    return np.asarray(out, dtype=np.int64)


def _design_n_eff(y: np.ndarray, m: np.ndarray, confidence: float) -> float:
    """Korn and Graubard's effective sample size of a pooled rate of clusters."""
    n, c = float(m.sum()), int(m.size)
    p = float(y.sum()) / n
    if c == 1:
        return 1.0
    var = c / (c - 1) * float(np.sum((y - p * m) ** 2)) / n**2
    if p in (0.0, 1.0):
        n_eff = float(c)  # no failure (or success) to estimate the correlation from
    else:
        n_eff = n if var == 0.0 else min(n, p * (1 - p) / var)
    alpha = 1.0 - confidence
    z = float(_scipy_stats.norm.ppf(1 - alpha / 2))
    t = float(_scipy_stats.t.ppf(1 - alpha / 2, c - 1))
    return n_eff * (z / t) ** 2


def _interval_at(p: float, n_eff: float, confidence: float, method: IntervalMethod):
    """The interval of a rate ``p`` observed on ``n_eff`` (real) trials.

    Written out rather than taken from scipy's ``BinomTestResult.proportion_ci``
    (what :func:`proportion` uses), which needs integer counts; ``n_eff`` is real.
    """
    alpha = 1.0 - confidence
    if method is IntervalMethod.WILSON:
        z = float(_scipy_stats.norm.ppf(1 - alpha / 2))
        centre = (p + z * z / (2 * n_eff)) / (1 + z * z / n_eff)
        half = z * math.sqrt(p * (1 - p) / n_eff + z * z / (4 * n_eff**2)) / (1 + z * z / n_eff)
        return max(0.0, min(centre - half, p)), min(1.0, max(centre + half, p))
    x = p * n_eff
    low = 0.0 if p == 0.0 else float(_scipy_stats.beta.ppf(alpha / 2, x, n_eff - x + 1))
    high = 1.0 if p == 1.0 else float(_scipy_stats.beta.ppf(1 - alpha / 2, x + 1, n_eff - x))
    return min(low, p), max(high, p)


def clustered_proportion(
    successes: Sequence[int],
    trials: Sequence[int],
    *,
    confidence: float = 0.95,
    method: IntervalMethod | str = IntervalMethod.WILSON,
) -> Proportion:
    r"""A pooled rate of trials that come in clusters, with an interval that counts the clusters.

    Trials of one cluster (e.g. the games of one target draw at several
    :math:`N`) are not independent; the pooled rate
    :math:`\hat p = \sum_i y_i / \sum_i m_i` of :math:`C` clusters
    (:math:`y_i` successes of :math:`m_i` trials) gets the interval of
    ``method`` at the effective sample size of Korn & Graubard (Survey
    Methodology 24, 1998):

    .. math::
        v = \frac{C}{C-1} \frac{\sum_i (y_i - \hat p\, m_i)^2}{n^2},\quad
        n_{eff} = \min\Bigl(n, \frac{\hat p (1 - \hat p)}{v}\Bigr)
        \Bigl(\frac{z_{\alpha/2}}{t_{\alpha/2,\,C-1}}\Bigr)^2

    (:math:`n = \sum m_i`; :math:`v` the linearised variance of the ratio
    estimator, so :math:`n / n_{eff}` is the design effect).  With
    :math:`\hat p` = 0 or 1 the data hold no estimate of the correlation and
    :math:`n_{eff} = C` (each cluster counts once) times the same factor; one
    cluster gives :math:`n_{eff} = 1`.  Wilson's interval takes the real
    :math:`n_{eff}`; Clopper-Pearson's the Beta quantiles at
    :math:`x = \hat p\, n_{eff}`.  When every cluster holds one trial the
    trials are independent and the result is :func:`proportion`'s, exactly.
    Deterministic (no resampling).  With few clusters holding the rare
    outcome the design effect is estimated from those few and the interval
    can cover less than ``confidence`` (``benchmarks/cluster_coverage.py``:
    0.86-0.93 at 95 % for :math:`p \ge 0.99` with correlated clusters).

    Parameters
    ----------
    successes, trials : sequence of int
        Per cluster, shape (C,): :math:`y_i` and :math:`m_i \ge 1`,
        :math:`0 \le y_i \le m_i`.  Empty: no trials.
    confidence : float
        In (0, 1).
    method : IntervalMethod or {"wilson", "clopper_pearson"}

    Returns
    -------
    Proportion
        With ``clusters`` = C and ``effective_trials`` = :math:`n_{eff}`
        (both None when every cluster holds one trial).

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming the bad argument.

    Examples
    --------
    >>> p = clustered_proportion([11] * 299 + [5], [11] * 300)   # 6 failures in one draw
    >>> p.successes, p.trials, p.clusters
    (3294, 3300, 300)
    >>> round(p.low, 4), round(p.high, 4), round(p.effective_trials, 1)
    (0.9897, 0.9997, 544.6)
    >>> clustered_proportion([1, 0, 1], [1, 1, 1]) == proportion(2, 3)
    True
    """
    y, m = _clusters("successes", successes), _clusters("trials", trials)
    if y.size != m.size:
        fail("trials", f"must have one count per cluster, as successes ({y.size})", len(m))
    if (m < 1).any():
        fail("trials", "must be >= 1 in every cluster", trials)
    if (y > m).any():
        fail("successes", "must be <= the cluster's trials", successes)
    confidence = _check_confidence(confidence)
    method = check_choice("method", method, IntervalMethod)
    x, n = int(y.sum()), int(m.sum())
    check_int("trials", n, maximum=MAX_TRIALS)
    if n == 0 or (m == 1).all():
        return proportion(x, n, confidence=confidence, method=method)
    rate = x / n
    n_eff = _design_n_eff(y, m, confidence)
    low, high = _interval_at(rate, n_eff, confidence, method)
    return Proportion(x, n, rate, low, high, confidence, method, int(m.size), n_eff)


@dataclass(frozen=True)
class McNemarResult:
    """The exact McNemar test of paired binary outcomes A and B.

    Attributes
    ----------
    pairs : int
        Paired observations.
    a_only, b_only : int
        Discordant pairs: success under A only (:math:`c`), under B only
        (:math:`b`).
    both, neither : int
        Concordant pairs.
    p_value : float
        Two-sided exact p-value of :math:`H_0`: the two success rates are
        equal.
    """

    pairs: int
    a_only: int
    b_only: int
    both: int
    neither: int
    p_value: float

    def to_dict(self) -> dict[str, object]:
        """Field name -> value."""
        return dataclasses.asdict(self)


def mcnemar_exact(a: Sequence[bool], b: Sequence[bool]) -> McNemarResult:
    """Exact McNemar test of two paired sequences of binary outcomes.

    Parameters
    ----------
    a, b : sequence of bool
        The outcome of each pair under A and under B (same length; e.g. "the
        game of seed s terminated" at :math:`N_{\\min} - 1` and at
        :math:`N_{\\min}` sensors).

    Returns
    -------
    McNemarResult

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        If the sequences differ in length or hold a non-boolean.

    Examples
    --------
    >>> r = mcnemar_exact([False] * 5, [True] * 5)   # 5 discordant pairs, all one way
    >>> r.b_only, r.p_value                          # 2 * 0.5 ** 5
    (5, 0.0625)
    """
    for name, seq in (("a", a), ("b", b)):
        if not is_sequence(seq):
            fail(name, "must be a sequence of booleans", seq)
    a, b = list(a), list(b)
    if len(a) != len(b):
        fail("b", f"must have the length of a ({len(a)})", len(b))
    for name, seq in (("a", a), ("b", b)):
        for i, x in enumerate(seq):
            if not isinstance(x, (bool, np.bool_)):
                fail(name, "must hold booleans only", x)
            seq[i] = bool(x)
    a_only = sum(x and not y for x, y in zip(a, b, strict=True))
    b_only = sum(y and not x for x, y in zip(a, b, strict=True))
    both = sum(x and y for x, y in zip(a, b, strict=True))
    neither = len(a) - a_only - b_only - both
    discordant = a_only + b_only
    if discordant == 0:
        p = 1.0
    else:
        p = float(_scipy_stats.binomtest(min(a_only, b_only), discordant, 0.5).pvalue)
    return McNemarResult(len(a), a_only, b_only, both, neither, min(p, 1.0))


@dataclass(frozen=True)
class QuantileInterval:
    """A sample quantile with its distribution-free confidence interval.

    Attributes
    ----------
    q : float
        The quantile level (0.5: the median).
    count : int
        Sample size.
    estimate : float or None
        The sample quantile, an order statistic (:func:`numpy.quantile`,
        ``method="inverted_cdf"``); None for an empty sample.
    low, high : float or None
        Order statistics :math:`x_{(r)}` and :math:`x_{(s)}`;
        ``-inf``/``inf`` when the sample is too small for that side.
    coverage : float or None
        The exact coverage :math:`P(r \\le B < s)` (>= the confidence).
    """

    q: float
    count: int
    estimate: float | None
    low: float | None
    high: float | None
    coverage: float | None

    def to_dict(self) -> dict[str, object]:
        """Field name -> value."""
        return dataclasses.asdict(self)


def quantile_interval(
    values: Sequence[float] | np.ndarray, q: float = 0.5, *, confidence: float = 0.95
) -> QuantileInterval:
    """Distribution-free confidence interval of a quantile (order statistics).

    Parameters
    ----------
    values : sequence of float
        The sample (NaN not allowed; ``inf`` allowed, e.g. for a game that
        did not end).
    q : float
        In (0, 1).
    confidence : float
        In (0, 1).

    Returns
    -------
    QuantileInterval

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        For NaN values or ``q``/``confidence`` outside (0, 1).

    Examples
    --------
    >>> ci = quantile_interval(list(range(1, 11)))   # x_(2), x_(9)
    >>> ci.low, ci.high, round(ci.coverage, 4)
    (2.0, 9.0, 0.9785)
    """
    q = check_real("q", q)
    if not 0.0 < q < 1.0:
        fail("q", "must be in (0, 1)", q)
    confidence = _check_confidence(confidence)
    if not is_sequence(values):
        fail("values", "must be a sequence of numbers", values)
    x = np.sort(as_float_array("values", values, finite=False).ravel())
    if np.isnan(x).any():
        fail("values", "must not hold NaN", values)
    n = int(x.size)
    if n == 0:
        return QuantileInterval(q, 0, None, None, None, None)
    alpha = 1.0 - confidence
    binom = _scipy_stats.binom(n, q)
    j = np.arange(n + 1)
    cdf = binom.cdf(j)
    below = j[cdf <= alpha / 2]
    r = int(below.max()) + 1 if below.size else 0  # 1-based rank; 0: -inf
    above = j[cdf >= 1 - alpha / 2]
    s = int(above.min()) + 1 if above.size else n + 1  # n + 1: +inf
    s = min(s, n + 1)
    low = float(x[r - 1]) if r >= 1 else -math.inf
    high = float(x[s - 1]) if s <= n else math.inf
    cover = float(binom.cdf(s - 1) - (binom.cdf(r - 1) if r >= 1 else 0.0))
    # the order statistic itself (no interpolation, so infinite values stay infinite)
    estimate = float(np.quantile(x, q, method="inverted_cdf"))
    return QuantileInterval(q, n, estimate, low, high, cover)
