"""Statistics of the blind pose-paired test (paper Sec. IV-C, Table III), pure functions.

- success rate with the Wilson score 95 % interval (the paper's 7/7 -> 64.6-100 %, 1/7 ->
  2.6-51.3 %);
- McNemar's exact test on the pose pairs: the two-sided binomial test of the discordant pairs
  (b = DIMC succeeded and static did not, c = the reverse) against p = 0.5 (the paper's 6 vs 0
  -> p = 0.031);
- median and range of the time to first view and of the time held, over the successes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

Z95 = 1.959963984540054


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a proportion, (low, high) in 0..1; (0, 1) for n = 0."""
    if n < 0 or not 0 <= successes <= n:
        raise ValueError(f'wilson: need 0 <= successes <= n, got {successes}/{n}')
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


def mcnemar_exact(a: Sequence[bool], b: Sequence[bool]) -> tuple[int, int, float]:
    """(n_ab, n_ba, p): discordant pairs where only ``a`` / only ``b`` succeeded, and the exact
    two-sided p-value (1.0 with no discordant pair)."""
    from scipy.stats import binomtest
    if len(a) != len(b):
        raise ValueError(f'mcnemar_exact: {len(a)} and {len(b)} outcomes are not paired')
    only_a = sum(1 for x, y in zip(a, b, strict=True) if x and not y)
    only_b = sum(1 for x, y in zip(a, b, strict=True) if y and not x)
    if only_a + only_b == 0:
        return 0, 0, 1.0
    return only_a, only_b, float(binomtest(only_a, only_a + only_b, 0.5).pvalue)


@dataclass(frozen=True)
class Spread:
    n: int
    median: float | None
    low: float | None
    high: float | None

    def text(self, unit: str = 's') -> str:
        if not self.n:
            return '-'
        return f'{self.median:.1f} {unit} ({self.low:.1f}-{self.high:.1f})'


def spread(values: Sequence[float | None]) -> Spread:
    """Median and range of the values that are not None."""
    v = sorted(float(x) for x in values if x is not None)
    if not v:
        return Spread(0, None, None, None)
    k = len(v)
    med = v[k // 2] if k % 2 else 0.5 * (v[k // 2 - 1] + v[k // 2])
    return Spread(k, med, v[0], v[-1])


@dataclass(frozen=True)
class ConditionSummary:
    condition: str
    n: int
    successes: int
    rate: float
    ci_low: float
    ci_high: float
    first_view: Spread
    held: Spread


def summarize(condition: str, outcomes: Sequence[dict]) -> ConditionSummary:
    """One condition over its episodes' scores (dicts with success, time_to_first_view_s,
    held_s)."""
    n = len(outcomes)
    k = sum(1 for o in outcomes if o['success'])
    lo, hi = wilson(k, n)
    ok = [o for o in outcomes if o['success']]
    return ConditionSummary(condition, n, k, k / n if n else 0.0, lo, hi,
                            spread([o['time_to_first_view_s'] for o in ok]),
                            spread([o['held_s'] for o in ok]))
