"""The claims engine: each headline claim is declared once, in its study's module, and shared code
computes its verdict from our numbers.

A claim is one of six kinds, each a small frozen dataclass whose test (threshold, band, margin,
tolerance, direction) is fixed when the study module is written, before any run:

=============  ==========================================================================
kind           the test
=============  ==========================================================================
``Threshold``  one quantity against a threshold (``<``, ``<=``, ``>``, ``>=``)
``Band``       one quantity (usually a ratio) inside ``[lo, hi]``
``Order``      two or more named quantities in a stated order, optionally by a margin
``Trend``      a sweep (x -> quantity): increasing, decreasing, flat, or levelling off
``Every``      every item of a set passes the same threshold (per channel, per group)
``Choice``     the expected candidate wins a grid (or is within a margin of the winner)
=============  ==========================================================================

``claim.evaluate(values, note=...)`` returns a :class:`Verdict`; the study's ``claims`` function
returns those, and :meth:`studylib.results.Run.claim` accepts nothing else.

Quantities
----------
A plain ``float`` (or int) is a deterministic number (a white-box fit, a simulation): it has no
interval. A list or array is one value per seed of a learned model: the point estimate is its
mean and the **interval is the 95 % Student-t interval of the mean over seeds**,
``mean ± t(0.975, n - 1) · s / √n``. A seeded quantity with a single seed has no interval.
Where a test compares two seeded quantities of the same length they are taken as paired (the
same seeds on the same data) and the interval is that of the per-seed difference; otherwise the
interval of a difference is bounded conservatively from the two intervals (low minus high, high
minus low).

Verdict levels (the only definition of them)
--------------------------------------------
``holds``
    The claim's test passes on the point estimate and, for seeded quantities, across the whole
    95 % interval of the quantity tested.
``partial``
    The point estimate passes but the seed interval crosses the threshold (or there is only one
    seed, so no interval can be checked); or the claim's direction holds but not the size the
    paper reports (a declared weaker bound, ``direction=``, passes where the claim's own bound
    does not; for a trend or an order, the sign is right across the interval but the margin is
    not reached).
``fails``
    Neither: the point estimate fails the test and no declared weaker bound passes.
``untestable``
    Our data cannot decide it: a quantity is missing or not finite, a sweep has too few points
    for its shape, or a choice among a grid is flat within the seed spread (the winner does not
    beat the runner-up across the interval, and the expected candidate is among the tied).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
from scipy import stats

LEVELS = ("holds", "partial", "fails", "untestable")
INTERVAL = "95 % Student-t interval of the mean over seeds"
_OPS = {"<": np.less, "<=": np.less_equal, ">": np.greater, ">=": np.greater_equal}


# -- quantities ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Quantity:
    """A point estimate with its interval (``lo == hi == mean`` when deterministic)."""

    mean: float
    lo: float
    hi: float
    n: int  # seeds; 0 for a deterministic number

    @property
    def seeded(self) -> bool:
        return self.n > 0

    @property
    def has_interval(self) -> bool:
        return self.n == 0 or self.n >= 2

    @property
    def finite(self) -> bool:
        return all(math.isfinite(v) for v in (self.mean, self.lo, self.hi))


def quantity(x) -> Quantity:
    """A float is deterministic; a sequence holds one value per seed (see the module doc)."""
    if isinstance(x, Quantity):
        return x
    if x is None:
        return Quantity(math.nan, math.nan, math.nan, 0)
    if isinstance(x, (bool, np.bool_)):
        raise TypeError("a claim quantity is a number or a list of per-seed numbers, not a bool")
    if np.ndim(x) == 0:
        v = float(x)
        return Quantity(v, v, v, 0)
    a = np.asarray(x, dtype=float).ravel()
    if a.size == 0:
        return Quantity(math.nan, math.nan, math.nan, 0)
    m = float(a.mean())
    if a.size == 1 or not np.all(np.isfinite(a)):
        return Quantity(m, m, m, int(a.size))
    half = float(stats.t.ppf(0.975, a.size - 1) * a.std(ddof=1) / math.sqrt(a.size))
    return Quantity(m, m - half, m + half, int(a.size))


def difference(a, b, relative: bool = False) -> Quantity:
    """``b - a`` (or ``b / a - 1`` when ``relative``): per seed when both are seeded lists of one
    length (paired), else bounded from the two intervals."""
    if not isinstance(a, Quantity) and not isinstance(b, Quantity) and np.ndim(a) == 1 == np.ndim(b) \
            and len(a) == len(b):
        a_, b_ = np.asarray(a, float), np.asarray(b, float)
        return quantity(b_ / a_ - 1 if relative else b_ - a_)
    qa, qb = quantity(a), quantity(b)
    n = max(qa.n, qb.n)
    if relative:
        if qa.lo <= 0 <= qa.hi:  # a ratio to an interval across zero is unbounded
            return Quantity(qb.mean / qa.mean - 1 if qa.mean else math.nan, -math.inf, math.inf, n)
        ends = [qb.lo / qa.lo, qb.lo / qa.hi, qb.hi / qa.lo, qb.hi / qa.hi]
        return Quantity(qb.mean / qa.mean - 1, min(ends) - 1, max(ends) - 1, n)
    return Quantity(qb.mean - qa.mean, qb.lo - qa.hi, qb.hi - qa.lo, n)


def _fmt(v: float) -> str:
    return f"{v:.4g}"


def _interval_text(q: Quantity) -> str:
    if not q.seeded:
        return ""
    if q.n < 2:
        return "1 seed, no interval"
    return f"[{_fmt(q.lo)}, {_fmt(q.hi)}] over {q.n} seeds"


def _compare(q: Quantity, op: str, bound: float) -> tuple[bool, bool]:
    """(point passes, whole interval passes) of ``q op bound``."""
    f = _OPS[op]
    point = bool(f(q.mean, bound))
    worst = q.hi if op in ("<", "<=") else q.lo
    return point, point and q.has_interval and bool(f(worst, bound))


# -- the verdict --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Verdict:
    """One scorecard row, as the engine computed it (see :meth:`row` for results.json)."""

    claim: "Claim"
    verdict: str
    ours: Any
    interval: list | None
    reason: str
    note: str = ""

    def __post_init__(self):
        if self.verdict not in LEVELS:
            raise ValueError(f"verdict must be one of {LEVELS}, got {self.verdict!r}")

    @property
    def id(self) -> str:
        return self.claim.id

    @property
    def holds(self) -> bool:
        return self.verdict == "holds"

    def row(self) -> dict:
        c = self.claim
        note = " ".join(s for s in (self.reason, self.note) if s)
        return {"id": c.id, "claim": c.text, "paper_value": _clean(c.paper_value), "ours": _clean(self.ours),
                "test": c.describe(), "verdict": self.verdict, "holds": self.holds, "beyond": c.beyond,
                "interval": _clean(self.interval), "note": note}


def _clean(obj):
    """Plain JSON: numpy → Python, a non-finite number → None (the reason is in the note)."""
    if isinstance(obj, Mapping):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    return obj


def _round(v: float, digits: int = 4):
    return float(f"{v:.{digits}g}") if math.isfinite(v) else None


def _point(q: Quantity):
    return _round(q.mean)


def _ivl(q: Quantity) -> list | None:
    return [_round(q.lo), _round(q.hi)] if q.seeded and q.n >= 2 else None


# -- the kinds ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Claim:
    """Fields every kind shares. ``paper_value`` is what the paper reports (None for a claim
    beyond the paper, which must not carry one); ``beyond`` marks a claim the paper does not make."""

    id: str
    text: str
    paper_value: Any = None
    beyond: bool = False

    def __post_init__(self):
        if not self.id or not self.id.replace("_", "").isalnum():
            raise ValueError(f"claim id {self.id!r}: letters, digits and _ only")
        if self.beyond and self.paper_value is not None:
            raise ValueError(f"claim {self.id}: a claim beyond the paper carries no paper value")

    def describe(self) -> str:  # pragma: no cover - every kind overrides
        raise NotImplementedError

    def _verdict(self, level, ours, interval, reason, note) -> Verdict:
        return Verdict(self, level, ours, interval, reason, note)

    def _untestable(self, why: str, ours=None, note: str = "") -> Verdict:
        return self._verdict("untestable", ours, None, f"Untestable: {why}.", note)

    def not_run(self, why: str) -> Verdict:
        """``untestable``: the profile does not run the experiment the claim reads (``why`` says
        which, and where it is run), so there is nothing to evaluate."""
        return self._untestable(f"not run in this profile: {why}")

    def on_part(self, verdict: Verdict, missing: str) -> Verdict:
        """``verdict``, computed on part of the set the claim is about (``missing`` names the rest,
        which this profile does not run), as a verdict on the whole set: ``fails`` stands, and
        every other level becomes ``untestable``. Sound only for a test that members added to
        the set can never make pass once it fails on the part: "every member passes", "the
        expected candidate is the best", "the spread of the set stays within a bound". The
        caller asserts that the claim is one of these."""
        if verdict.claim is not self:
            raise ValueError(f"claim {self.id}: on_part got the verdict of {verdict.claim.id}")
        if verdict.verdict == "fails":
            return Verdict(self, "fails", verdict.ours, verdict.interval,
                           f"{verdict.reason} It fails on part of the set, so it fails on the whole set: "
                           f"the rest of the set ({missing}), not run in this profile, cannot change that.",
                           verdict.note)
        if verdict.verdict == "untestable":
            return Verdict(self, "untestable", verdict.ours, None,
                           f"{verdict.reason} The rest of the set ({missing}) is not run in this profile.",
                           verdict.note)
        return Verdict(self, "untestable", verdict.ours, None,
                       f"Untestable: on the part this profile runs it would be {verdict.verdict} "
                       f"({verdict.reason.rstrip('.')}), but the rest of the set ({missing}) is not run "
                       f"in this profile and could change it.", verdict.note)


def _level_of_bound(q: Quantity, op: str, bound: float, direction: float | None) -> tuple[str, str]:
    point, whole = _compare(q, op, bound)
    ivl = _interval_text(q)
    if whole:
        return "holds", ""
    if point:
        return "partial", f"Partial: the point estimate passes {op} {_fmt(bound)} but not the interval ({ivl})."
    if direction is not None:
        dpoint, dwhole = _compare(q, op, direction)
        if dwhole or (dpoint and not q.has_interval):  # one seed: the point estimate is all there is
            return "partial", (f"Partial: the direction holds ({op} {_fmt(direction)}) but not the paper's size "
                               f"({op} {_fmt(bound)}).")
    return "fails", ""


@dataclass(frozen=True)
class Threshold(Claim):
    """``value op threshold``; ``direction``: a weaker bound of the same sense (the effect's sign)
    whose passing alone makes the claim ``partial``."""

    op: str = "<"
    threshold: float = 0.0
    direction: float | None = None

    def __post_init__(self):
        super().__post_init__()
        if self.op not in _OPS:
            raise ValueError(f"claim {self.id}: op must be one of {', '.join(_OPS)}")
        if self.direction is not None and not _OPS[self.op](self.threshold, self.direction) \
                and self.threshold != self.direction:
            raise ValueError(f"claim {self.id}: direction= must be weaker than the threshold")

    def describe(self) -> str:
        return f"{self.op} {_fmt(self.threshold)}" + (f" (direction {self.op} {_fmt(self.direction)})"
                                                      if self.direction is not None else "")

    def evaluate(self, value, note: str = "") -> Verdict:
        q = quantity(value)
        if not q.finite:
            return self._untestable("the quantity could not be computed", None, note)
        level, reason = _level_of_bound(q, self.op, self.threshold, self.direction)
        return self._verdict(level, _point(q), _ivl(q), reason, note)


@dataclass(frozen=True)
class Band(Claim):
    """``lo <= value <= hi`` (a ratio within a factor of the paper's, say)."""

    lo: float = 0.0
    hi: float = 0.0

    def __post_init__(self):
        super().__post_init__()
        if not self.lo < self.hi:
            raise ValueError(f"claim {self.id}: band needs lo < hi")

    def describe(self) -> str:
        return f"in [{_fmt(self.lo)}, {_fmt(self.hi)}]"

    def evaluate(self, value, note: str = "") -> Verdict:
        q = quantity(value)
        if not q.finite:
            return self._untestable("the quantity could not be computed", None, note)
        point = self.lo <= q.mean <= self.hi
        whole = point and q.has_interval and self.lo <= q.lo and q.hi <= self.hi
        if whole:
            level, reason = "holds", ""
        elif point:
            level, reason = "partial", f"Partial: the point estimate is in the band, the interval ({_interval_text(q)}) is not."
        else:
            level, reason = "fails", ""
        return self._verdict(level, _point(q), _ivl(q), reason, note)


@dataclass(frozen=True)
class Order(Claim):
    """``names`` in this order: ``values[names[0]] < values[names[1]] < ...`` (``ascending``) or
    the reverse (``descending``), each step by more than ``margin`` (relative to the smaller
    when ``relative``). A step whose sign holds across the interval but not the margin is partial."""

    names: tuple = ()
    descending: bool = False
    margin: float = 0.0
    relative: bool = False

    def __post_init__(self):
        super().__post_init__()
        if len(self.names) < 2 or len(set(self.names)) != len(self.names):
            raise ValueError(f"claim {self.id}: an order needs two or more distinct names")
        if self.margin < 0:
            raise ValueError(f"claim {self.id}: a negative margin would let the opposite order pass")

    def describe(self) -> str:
        sign = " > " if self.descending else " < "
        m = (f" by > {self.margin:.0%}" if self.relative else f" by > {_fmt(self.margin)}") if self.margin else ""
        return sign.join(self.names) + m

    def evaluate(self, values: Mapping[str, Any], note: str = "") -> Verdict:
        missing = [n for n in self.names if n not in values]
        if missing:
            raise KeyError(f"claim {self.id}: no value for {', '.join(missing)}")
        qs = {n: quantity(values[n]) for n in self.names}
        ours = {n: _point(qs[n]) for n in self.names}
        if not all(q.finite for q in qs.values()):
            return self._untestable("a quantity could not be computed", ours, note)
        levels, reasons, ivls = [], [], []
        for a, b in zip(self.names, self.names[1:]):
            lo_name, hi_name = (b, a) if self.descending else (a, b)
            d = difference(values[lo_name], values[hi_name], self.relative)  # should be > margin
            level, reason = _level_of_bound(d, ">", self.margin, 0.0 if self.margin else None)
            levels.append(level)
            ivls.append(_ivl(d))
            if reason:
                reasons.append(f"{a} vs {b}: {reason}")
        level = _combine(levels)
        interval = ivls[0] if len(ivls) == 1 else (ivls if any(ivls) else None)
        return self._verdict(level, ours, interval, " ".join(reasons), note)


def _combine(levels: Sequence[str]) -> str:
    """All must hold: any fail fails; else any untestable is untestable; else any partial is partial."""
    for level in ("fails", "untestable", "partial"):
        if level in levels:
            return level
    return "holds"


@dataclass(frozen=True)
class Every(Claim):
    """Each item of ``values`` passes ``op threshold`` (``direction``: as for :class:`Threshold`)."""

    op: str = "<"
    threshold: float = 0.0
    direction: float | None = None

    def describe(self) -> str:
        return f"every item {self.op} {_fmt(self.threshold)}"

    def evaluate(self, values: Mapping[str, Any], note: str = "") -> Verdict:
        if not values:
            return self._untestable("the set is empty", {}, note)
        qs = {str(k): quantity(v) for k, v in values.items()}
        ours = {k: _point(q) for k, q in qs.items()}
        levels, reasons = [], []
        for k, q in qs.items():
            if not q.finite:
                levels.append("untestable")
                reasons.append(f"{k} could not be computed.")
                continue
            level, reason = _level_of_bound(q, self.op, self.threshold, self.direction)
            levels.append(level)
            if level == "fails":
                reasons.append(f"{k} fails ({_fmt(q.mean)}).")
            elif reason:
                reasons.append(f"{k}: {reason}")
        ivl = {k: _ivl(q) for k, q in qs.items() if _ivl(q)}
        return self._verdict(_combine(levels), ours, ivl or None, " ".join(reasons), note)


@dataclass(frozen=True)
class Trend(Claim):
    """A sweep ``{x: quantity}`` against a shape.

    ``increasing``/``decreasing``: last minus first (relative to the first when ``relative``)
    beyond ``tol`` in that direction. ``flat``: every point within ``tol`` of the first.
    ``levels_off``: changes beyond ``tol`` in ``direction`` from the first point up to ``knee``
    (inclusive), then stays within ``tol`` of the knee's value: a curve that never moved does
    not "level off" (it fails).
    """

    shape: str = "decreasing"
    tol: float = 0.0
    relative: bool = True
    knee: float | None = None
    direction: str = "decreasing"  # of levels_off's first part

    def __post_init__(self):
        super().__post_init__()
        if self.shape not in ("increasing", "decreasing", "flat", "levels_off"):
            raise ValueError(f"claim {self.id}: unknown trend shape {self.shape!r}")
        if self.shape == "levels_off" and (self.knee is None or self.direction not in ("increasing", "decreasing")):
            raise ValueError(f"claim {self.id}: levels_off needs knee= and direction= increasing|decreasing")

    def describe(self) -> str:
        t = f"{self.tol:.0%}" if self.relative else _fmt(self.tol)
        if self.shape == "levels_off":
            return f"{self.direction} by > {t} up to x = {_fmt(self.knee)}, then within ±{t}"
        if self.shape == "flat":
            return f"flat within ±{t}"
        return f"{self.shape} by > {t} (last vs first)"

    def _change(self, values, a, b, sign: int, direction_counts: bool = True) -> tuple[str, str, Quantity]:
        d = difference(values[a], values[b], self.relative)
        if sign < 0:
            d = Quantity(-d.mean, -d.hi, -d.lo, d.n)
        level, reason = _level_of_bound(d, ">", self.tol, 0.0 if direction_counts else None)
        return level, reason, d

    def _flat(self, values, ref, xs) -> tuple[str, str]:
        levels, reasons = [], []
        for x in xs:
            signed = difference(values[ref], values[x], self.relative)
            d = Quantity(abs(signed.mean), 0.0, max(abs(signed.lo), abs(signed.hi)), signed.n)
            level, _ = _level_of_bound(d, "<=", self.tol, None)
            levels.append(level)
            if level != "holds":
                fmt = (lambda v: f"{v:+.1%}") if self.relative else (lambda v: f"{v:+.3g}")
                reasons.append(f"x = {x} vs {ref}: {fmt(signed.mean)}"
                               + (f" (interval {fmt(signed.lo)} to {fmt(signed.hi)})" if level == "partial" else ""))
        level = _combine(levels)
        tol = f"{self.tol:.0%}" if self.relative else f"{self.tol:.3g}"
        return level, ("" if level == "holds" else
                       f"{'Partial' if level == 'partial' else 'Not flat'} within ±{tol}: " + ", ".join(reasons) + ".")

    def evaluate(self, values: Mapping[Any, Any], note: str = "") -> Verdict:
        xs = sorted(values)
        qs = {x: quantity(values[x]) for x in xs}
        ours = {str(x): _point(qs[x]) for x in xs}
        if not all(q.finite for q in qs.values()):
            return self._untestable("a point of the sweep could not be computed", ours, note)
        if len(xs) < 2:
            return self._untestable("the sweep has fewer than two points", ours, note)
        if self.shape in ("increasing", "decreasing"):
            level, reason, d = self._change(values, xs[0], xs[-1], 1 if self.shape == "increasing" else -1)
            return self._verdict(level, ours, _ivl(d), reason, note)
        if self.shape == "flat":
            level, reason = self._flat(values, xs[0], xs[1:])
            return self._verdict(level, ours, None, reason, note)
        before = [x for x in xs if x <= self.knee]
        after = [x for x in xs if x > self.knee]
        if len(before) < 2 or not after:
            return self._untestable(f"the sweep needs two points up to x = {_fmt(self.knee)} and one beyond",
                                    ours, note)
        knee = before[-1]
        # a move within the tolerance is no move: the curve must change before it can level off
        l1, r1, d1 = self._change(values, xs[0], knee, 1 if self.direction == "increasing" else -1, False)
        l2, r2 = self._flat(values, knee, after)
        if l1 == "fails":
            r1 = f"It does not move beyond ±{self.tol:.3g} before x = {_fmt(knee)}, so it cannot level off."
        level = _combine([l1, l2])
        return self._verdict(level, ours, _ivl(d1), " ".join(r for r in (r1, r2) if r), note)


@dataclass(frozen=True)
class Choice(Claim):
    """``expected`` is the best of a grid (``better`` lower or higher values).

    Without ``within``: the winner must beat the runner-up across the interval of their
    difference; if it does not, the grid is flat within the seed spread and the claim is
    untestable when ``expected`` is among the tied candidates (fails otherwise). With ``within``:
    ``expected`` is within that relative margin of the winner (interval of the ratio included).
    """

    expected: str = ""
    better: str = "lower"
    within: float | None = None

    def __post_init__(self):
        super().__post_init__()
        if self.better not in ("lower", "higher"):
            raise ValueError(f"claim {self.id}: better must be 'lower' or 'higher'")

    def describe(self) -> str:
        b = "lowest" if self.better == "lower" else "highest"
        if self.within is not None:
            return f"{self.expected} within {self.within:.0%} of the {b}"
        return f"{self.expected} the {b}, beyond the seed spread"

    def evaluate(self, values: Mapping[str, Any], note: str = "") -> Verdict:
        qs = {str(k): quantity(v) for k, v in values.items()}
        ours = {k: _point(q) for k, q in qs.items()}
        if self.expected not in qs:
            return self._untestable(f"{self.expected} is not in this profile's grid", ours, note)
        if len(qs) < 2:
            return self._untestable("the grid has one candidate", ours, note)
        if not all(q.finite for q in qs.values()):
            return self._untestable("a candidate could not be computed", ours, note)
        sign = 1 if self.better == "lower" else -1
        ranked = sorted(qs, key=lambda k: sign * qs[k].mean)
        winner = ranked[0]
        raw = {str(k): v for k, v in values.items()}

        def lead(k):  # how far k is behind the winner, positive = behind
            d = difference(raw[winner], raw[k], relative=self.within is not None)
            return d if sign > 0 else Quantity(-d.mean, -d.hi, -d.lo, d.n)

        if self.within is not None:
            if winner == self.expected:
                return self._verdict("holds", ours, None, f"{winner} is the best.", note)
            d = lead(self.expected)
            level, reason = _level_of_bound(d, "<=", self.within, None)
            return self._verdict(level, ours, _ivl(d), f"{winner} is the best; {self.expected} is "
                                 f"{d.mean:+.1%} off it. {reason}".strip(), note)
        tied = [k for k in ranked[1:] if not _level_of_bound(lead(k), ">", 0.0, None)[0] == "holds"]
        runner = ranked[1]
        d = lead(runner)
        if not tied:
            level = "holds" if winner == self.expected else "fails"
            return self._verdict(level, ours, _ivl(d), f"{winner} wins, ahead of {runner} beyond the seed spread.", note)
        if self.expected == winner or self.expected in tied:
            return self._verdict("untestable", ours, _ivl(d),
                                 f"Untestable: {winner} leads but {', '.join(tied)} "
                                 f"{'is' if len(tied) == 1 else 'are'} within the seed spread of it.", note)
        return self._verdict("fails", ours, _ivl(d), f"{winner} wins; {self.expected} is behind it beyond the seed spread.",
                             note)


# -- scorecards -----------------------------------------------------------------------------------
def counts(rows: Sequence[Mapping]) -> dict:
    """Verdict counts of the paper's claims and, apart, of those beyond the paper."""
    out = {}
    for part, beyond in (("paper", False), ("beyond", True)):
        sel = [r for r in rows if bool(r.get("beyond", False)) == beyond]
        out[part] = {"n": len(sel), **{lv: sum(r.get("verdict") == lv for r in sel) for lv in LEVELS}}
    return out


def headline(rows: Sequence[Mapping]) -> str:
    """"k of n of the paper's claims reproduced (...)", with the beyond-paper rows beside it."""
    c = counts(rows)
    p, b = c["paper"], c["beyond"]
    text = (f"{p['holds']} of {p['n']} of the paper's claims reproduced ({p['partial']} partial, "
            f"{p['fails']} fail, {p['untestable']} untestable)")
    if b["n"]:
        text += f"; beyond the paper, {b['holds']} of {b['n']} hold"
    return text


class Declared(tuple):
    """A study's declared claims, in scorecard order: a tuple of :class:`Claim` that is also
    looked up by id (``CLAIMS["wb_misfit_10pct"]``). Made by :func:`declare`."""

    def __getitem__(self, key):
        if isinstance(key, str):
            for c in self:
                if c.id == key:
                    return c
            raise KeyError(f"no claim {key!r} declared; declared: {', '.join(c.id for c in self)}")
        return super().__getitem__(key)


def declare(*claims: Claim) -> Declared:
    """Fix a study's claims before any run: each a :class:`Claim`, ids unique (else TypeError or
    ValueError, naming them)."""
    wrong = [c for c in claims if not isinstance(c, Claim)]
    if wrong:
        raise TypeError(f"declare takes claims of the engine's kinds, got {wrong!r}")
    ids = [c.id for c in claims]
    if len(set(ids)) != len(ids):
        raise ValueError("claim ids declared twice: " + ", ".join(sorted({i for i in ids if ids.count(i) > 1})))
    return Declared(claims)


def check_declared(declared: Sequence[Claim], verdicts: Sequence[Verdict]) -> None:
    """Raise unless every verdict comes from one of ``declared`` (each at most once)."""
    ids = [c.id for c in declared]
    if len(set(ids)) != len(ids):
        raise ValueError("claim ids declared twice: " + ", ".join(sorted({i for i in ids if ids.count(i) > 1})))
    seen = set()
    for v in verdicts:
        if not isinstance(v, Verdict) or not any(v.claim is c for c in declared):
            raise ValueError(f"claim {getattr(v, 'id', v)!r} is not one of the declared claims")
        if v.id in seen:
            raise ValueError(f"claim {v.id!r} evaluated twice")
        seen.add(v.id)


__all__ = ["LEVELS", "INTERVAL", "Quantity", "quantity", "difference", "Verdict", "Claim", "Threshold", "Band",
           "Order", "Every", "Trend", "Choice", "counts", "headline", "Declared", "declare", "check_declared"]
