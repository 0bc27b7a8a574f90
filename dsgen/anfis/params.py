"""ANFIS parameters: the value every later stage (model file, design spec, emitters) reads.

A zero-order Takagi-Sugeno ANFIS with ``n`` inputs and ``m`` membership functions per input
has ``m**n`` rules. The MFs live on the unit axis of each input (the normalized feature,
``x = 0`` and ``1`` the ends of its range). dsgen's trainer makes generalized bells, given by
the arrays ``a``, ``b``, ``e``; membership function ``j`` of input ``i``::

    mu_ij(x) = 1 / (1 + |(x - e_ij) / a_ij| ** (2 b_ij))

A network may instead name any MATLAB MF type per input and MF (``mfs``: one
:class:`UnitMf` per input and MF, evaluated by the registry :mod:`dsgen.fis.mf`); ``a``, ``b``,
``e`` then hold no values (NaN) and :attr:`AnfisParams.is_gbell` is false. The hardware never
sees the type: each MF becomes a ROM over the input code (``range_analysis.mu_tables``).

Rule ``r`` combines MF ``rule_mf_indices(n, m)[r, i]`` of every input ``i``; rules are
ordered with the last input varying fastest (MATLAB genfis1 order), i.e. the MF indices
are the base-``m`` digits of ``r``, most significant first. Output ``y = N / D`` with
``N = sum_r w_r c_r`` and ``D = sum_r w_r``, ``w_r = prod_i mu_{i, j_i(r)}(x_i)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from dsgen.fis.mf import MF_TYPES, check_params

#: MATLAB's defuzzification methods of a Sugeno system: ``y = N / D`` and ``y = N``.
DEFUZZ_METHODS: tuple[str, ...] = ("wtaver", "wtsum")
#: MATLAB's AND methods: the product and the minimum of a rule's antecedent degrees.
AND_METHODS: tuple[str, ...] = ("prod", "min")
#: MATLAB's OR methods: the maximum and the probabilistic OR ``a + b - a b`` of a rule's degrees.
OR_METHODS: tuple[str, ...] = ("max", "probor")
#: MATLAB's rule connectives (the ``: 1`` / ``: 2`` after a ``.fis`` rule line).
AND, OR = 1, 2


def rule_mf_indices(n_inputs: int, n_mfs: int) -> np.ndarray:
    """``(m**n, n)`` int array: the MF index of each input in each rule (last input fastest)."""
    r = np.arange(n_mfs**n_inputs)
    digits = [(r // n_mfs ** (n_inputs - 1 - i)) % n_mfs for i in range(n_inputs)]
    return np.stack(digits, axis=1).astype(np.int64)


@dataclass(frozen=True)
class UnitMf:
    """One membership function on an input's unit axis: its MATLAB type and parameters
    (MATLAB's order, checked by :func:`dsgen.fis.mf.check_params` when built)."""

    type: str
    params: tuple[float, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", check_params(self.type, self.params))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The degrees of membership of *x* (float64, the shape of *x*)."""
        return MF_TYPES[self.type].function(x, self.params)

    def to_dict(self) -> dict:
        return {"type": self.type, "params": list(self.params)}


#: The MFs of a network given by type: ``mfs[i][j]`` is MF ``j`` of input ``i``.
UnitMfs = tuple[tuple[UnitMf, ...], ...]


@dataclass(frozen=True, eq=False)
class AnfisParams:
    """Parameters of one ANFIS. ``a``, ``b``, ``e``: ``(n, m)`` float64; ``c``: ``(m**n,)``;
    ``mfs``: ``None`` (generalized bells ``a``, ``b``, ``e``) or one :class:`UnitMf` per input
    and MF (``a``, ``b``, ``e`` are then NaN; build it with :meth:`from_mfs`)."""

    a: np.ndarray
    b: np.ndarray
    e: np.ndarray
    c: np.ndarray
    mfs: UnitMfs | None = None
    rules: np.ndarray | None = None
    """``None``: the grid; else ``(R, n)`` ints, MATLAB's antecedents (``docs/rules.md``): ``j > 0``
    MF ``j`` (1-based), ``0`` input not used (factor 1), ``-j`` NOT MF ``j`` (``1 - mu``)."""
    weights: np.ndarray | None = None
    """``None``: every rule of weight 1; else ``(R,)`` rule weights in [0, 1] (MATLAB's), a factor
    of the rule's firing strength in both ``N`` and ``D``."""
    defuzz: str = "wtaver"
    """MATLAB's ``DefuzzMethod``: ``wtaver`` (``y = N / D``) or ``wtsum`` (``y = N``)."""
    and_method: str = "prod"
    """MATLAB's ``AndMethod``: ``prod`` (``w_r = prod_i f_ri``) or ``min`` (``w_r = min_i f_ri``)."""
    connectives: np.ndarray | None = None
    """``None``: every rule is an AND rule; else ``(R,)`` MATLAB connectives, ``1`` (AND: the
    ``and_method`` of the rule's degrees) or ``2`` (OR: the ``or_method`` of the degrees of the
    inputs the rule uses; an unused input is skipped, ``docs/rules.md``)."""
    or_method: str = "probor"
    """MATLAB's ``OrMethod`` of the OR rules: ``max`` or ``probor`` (``a + b - a b``)."""
    p: np.ndarray | None = None
    """``None``: zero-order (rule ``r`` outputs ``c_r``); else ``(R, n)`` first-order coefficients on
    the UNIT axes: rule ``r`` outputs ``f_r = c_r + sum_i p_ri u_i`` (MATLAB's ``linear`` output MF;
    ``model.json`` holds them in the inputs' physical units: :meth:`to_dict`, ``docs/datapath.md``)."""

    def __post_init__(self) -> None:
        if self.a.ndim != 2 or self.a.shape != self.b.shape or self.a.shape != self.e.shape:
            raise ValueError("a, b, e must all have shape (n_inputs, n_mfs)")
        n, m = self.a.shape
        counts = (m,) * n
        if self.mfs is not None:
            mfs = tuple(tuple(row) for row in self.mfs)
            if len(mfs) != n or max((len(row) for row in mfs), default=0) != m or any(not row for row in mfs):
                raise ValueError(f"mfs must hold 1 to {m} MFs for each of {n} inputs")
            if not all(isinstance(mf, UnitMf) for row in mfs for mf in row):
                raise ValueError("mfs must hold UnitMf values")
            object.__setattr__(self, "mfs", mfs)
            counts = tuple(len(row) for row in mfs)
        if self.rules is not None:
            rules = np.array(self.rules, dtype=np.int64)
            if rules.ndim != 2 or rules.shape[1] != n or rules.shape[0] < 1:
                raise ValueError(f"rules must have shape (R, {n})")
            if np.any(np.abs(rules) > np.asarray(counts)[None, :]):
                raise ValueError("a rule names an MF index beyond its input's MF count")
            rules.setflags(write=False)
            object.__setattr__(self, "rules", rules)
            n_rules = rules.shape[0]
        else:
            n_rules = int(np.prod(counts))
        if self.c.shape != (n_rules,):
            raise ValueError(f"c must have shape ({n_rules},) for {n} inputs x {list(counts)} MFs")
        if self.p is not None:
            p = np.array(self.p, dtype=np.float64)
            if p.shape != (n_rules, n) or not np.all(np.isfinite(p)):
                raise ValueError(f"p must hold ({n_rules}, {n}) finite linear coefficients")
            p.setflags(write=False)
            object.__setattr__(self, "p", p)
        if self.defuzz not in DEFUZZ_METHODS:
            raise ValueError(f"defuzz must be one of {', '.join(DEFUZZ_METHODS)}")
        if self.and_method not in AND_METHODS:
            raise ValueError(f"and_method must be one of {', '.join(AND_METHODS)}")
        if self.or_method not in OR_METHODS:
            raise ValueError(f"or_method must be one of {', '.join(OR_METHODS)}")
        if self.connectives is not None:
            conn = np.array(self.connectives, dtype=np.int64)
            if conn.shape != (n_rules,) or not np.all((conn == AND) | (conn == OR)):
                raise ValueError(f"connectives must be {n_rules} rule connectives, 1 (AND) or 2 (OR)")
            conn.setflags(write=False)
            object.__setattr__(self, "connectives", None if np.all(conn == AND) else conn)
        if self.weights is not None:
            weights = np.array(self.weights, dtype=np.float64)
            if weights.shape != (n_rules,) or not np.all((weights >= 0) & (weights <= 1)):
                raise ValueError(f"weights must be {n_rules} rule weights in [0, 1]")
            weights.setflags(write=False)
            object.__setattr__(self, "weights", weights)

    @classmethod
    def from_mfs(
        cls,
        mfs: Sequence[Sequence[UnitMf]],
        c: np.ndarray,
        rules: np.ndarray | None = None,
        weights: np.ndarray | None = None,
        defuzz: str = "wtaver",
        and_method: str = "prod",
        connectives: np.ndarray | None = None,
        or_method: str = "probor",
    ) -> "AnfisParams":
        """A network of MFs of any type (any number per input with *rules*, else the grid),
        consequents *c*, rule *weights* (``None``: all 1) and *connectives* (``None``: all AND)."""
        rows = tuple(tuple(row) for row in mfs)
        if not rows or not rows[0]:
            raise ValueError("mfs must hold at least one input with at least one MF")
        nan = np.full((len(rows), max(len(row) for row in rows)), np.nan)
        return cls(
            a=nan,
            b=nan.copy(),
            e=nan.copy(),
            c=np.asarray(c, dtype=np.float64),
            mfs=rows,
            rules=rules,
            weights=weights,
            defuzz=defuzz,
            and_method=and_method,
            connectives=connectives,
            or_method=or_method,
        )

    @property
    def mf_counts(self) -> tuple[int, ...]:
        """MFs of each input (``n_mfs`` on every input for bells)."""
        if self.mfs is not None:
            return tuple(len(row) for row in self.mfs)
        return (self.n_mfs,) * self.n_inputs

    @property
    def is_grid(self) -> bool:
        """True for the grid of equal MF counts (no rule list, no weights, ``wtaver``, ``prod``, no OR):
        ``rule_mf_indices`` order."""
        plain = self.weights is None and self.defuzz == "wtaver" and self.and_method == "prod"
        return plain and self.connectives is None and self.rules is None and len(set(self.mf_counts)) == 1

    def antecedents(self) -> np.ndarray:
        """``(R, n)`` MATLAB antecedents of the rules (the grid's: every MF combination, 1-based)."""
        if self.rules is not None:
            return np.asarray(self.rules)
        counts = self.mf_counts
        r = np.arange(int(np.prod(counts)))
        digits = [(r // int(np.prod(counts[i + 1 :]))) % counts[i] for i in range(len(counts))]
        return np.stack(digits, axis=1).astype(np.int64) + 1

    @property
    def is_gbell(self) -> bool:
        """True for a network of generalized bells given by ``a``, ``b``, ``e`` (dsgen's trainer)."""
        return self.mfs is None

    def unit_mfs(self) -> UnitMfs:
        """Every MF as a :class:`UnitMf` (a bell of ``a``, ``b``, ``e`` as ``gbellmf [a b e]``)."""
        if self.mfs is not None:
            return self.mfs
        return tuple(
            tuple(
                UnitMf("gbellmf", (float(self.a[i, j]), float(self.b[i, j]), float(self.e[i, j])))
                for j in range(self.n_mfs)
            )
            for i in range(self.n_inputs)
        )

    @property
    def n_inputs(self) -> int:
        return int(self.a.shape[0])

    @property
    def n_mfs(self) -> int:
        return int(self.a.shape[1])

    @property
    def n_rules(self) -> int:
        return int(self.c.shape[0])

    def membership(self, x: np.ndarray) -> np.ndarray:
        """``(N, n, m)`` membership degrees for inputs ``x`` of shape ``(N, n)`` (float64)."""
        x = np.asarray(x, dtype=np.float64)
        if self.mfs is not None:
            mu = np.zeros((x.shape[0], self.n_inputs, self.n_mfs))  # 0 beyond an input's own MFs
            for i, row in enumerate(self.mfs):
                for j, mf in enumerate(row):
                    mu[:, i, j] = mf(x[:, i])
            return mu
        with np.errstate(over="ignore"):  # |z| or |z|**(2b) overflowing to inf is mu = 0, the exact limit
            z = np.abs((x[:, :, None] - self.e[None]) / self.a[None])
            return 1.0 / (1.0 + z ** (2.0 * self.b[None]))

    def or_mask(self) -> np.ndarray:
        """``(R,)`` bool: True for an OR rule."""
        return np.zeros(self.n_rules, dtype=bool) if self.connectives is None else np.asarray(self.connectives) == OR

    def rule_weights(self, x: np.ndarray) -> np.ndarray:
        """``(N, R)`` rule firing strengths (product or min AND, max or probor OR; NOT ``1 - mu``;
        an unused input is 1 in an AND rule and 0, the OR's neutral element, in an OR rule)."""
        mu = self.membership(x)
        w = np.ones((mu.shape[0], self.n_rules))
        if self.rules is None and self.mfs is None:
            idx = rule_mf_indices(self.n_inputs, self.n_mfs)
            for i in range(self.n_inputs):
                w = w * mu[:, i, idx[:, i]]
            return w
        ante = self.antecedents()
        is_or = self.or_mask()
        v = np.zeros_like(w)  # the OR rules' fold (max(0, f) = probor(0, f) = f: 0 skips an input)
        for i in range(self.n_inputs):
            j = ante[:, i]
            f = mu[:, i, np.abs(j) - 1]
            f = np.where(j < 0, 1.0 - f, f)
            w = np.minimum(w, np.where(j == 0, 1.0, f)) if self.and_method == "min" else w * np.where(j == 0, 1.0, f)
            if is_or.any():
                g = np.where(j == 0, 0.0, f)
                v = np.maximum(v, g) if self.or_method == "max" else v + g - v * g
        w = np.where(is_or[None, :], v, w)
        return w if self.weights is None else w * self.weights

    def evaluate(self, x: np.ndarray) -> np.ndarray:
        """Floating-point output ``y = N / D`` (``wtsum``: ``y = N``) for inputs ``x`` of shape ``(N, n)``.

        ``D`` is 0 only where no rule fires (or every rule weight underflows: an input far from
        every MF); ``y`` is 0 there, the hardware divider's output for ``D = 0`` (a model that
        names its output range answers the range's midpoint instead, as MATLAB: ``docs/rules.md``).
        """
        w = self.rule_weights(x)
        n_sum, d_sum = w @ self.c, w.sum(axis=1)
        if self.p is not None:  # first order: f_r = c_r + sum_i p_ri x_i
            n_sum = n_sum + np.einsum("nr,ni,ri->n", w, np.asarray(x, dtype=np.float64), self.p)
        if self.defuzz == "wtsum":
            return np.where(d_sum > 0, n_sum, 0.0)
        return np.divide(n_sum, d_sum, out=np.zeros_like(n_sum), where=d_sum > 0)

    def to_dict(self, lo: np.ndarray | None = None, span: np.ndarray | None = None) -> dict[str, list]:
        """``{a, b, e, c}`` for bells, ``{mfs, c}`` for MFs given by type (the model file's layout);
        first order adds ``p`` and writes ``c`` and ``p`` in the physical units of inputs of ranges
        ``lo .. lo + span`` (:func:`linear_to_physical`; both needed then)."""
        out: dict[str, list]
        if self.mfs is not None:
            out = {"mfs": [[mf.to_dict() for mf in row] for row in self.mfs], "c": np.asarray(self.c).tolist()}
        else:
            out = {k: np.asarray(getattr(self, k)).tolist() for k in ("a", "b", "e", "c")}
        if self.p is not None:
            if lo is None or span is None:
                raise ValueError("a first-order network's model-file form needs the input ranges (lo, span)")
            q, p = linear_to_physical(self.c, self.p, lo, span)
            out.update(c=q.tolist(), p=p.tolist())
        return out

    @classmethod
    def from_dict(cls, d: dict) -> "AnfisParams":
        if "mfs" in d:
            mfs = [[UnitMf(mf["type"], tuple(mf["params"])) for mf in row] for row in d["mfs"]]
            return cls.from_mfs(mfs, np.asarray(d["c"], dtype=np.float64))
        a, b, e, c = (np.asarray(d[k], dtype=np.float64) for k in ("a", "b", "e", "c"))
        return cls(a=a, b=b, e=e, c=c)


def linear_to_unit(q: np.ndarray, p: np.ndarray, lo: np.ndarray, span: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First-order consequents ``f_r = q_r + sum_i p_ri x_i`` on physical inputs ``x_i = lo_i +
    span_i u_i`` as ``(c, p_unit)`` on the unit axes: ``c_r = q_r + sum_i p_ri lo_i``,
    ``p_unit_ri = p_ri span_i``."""
    p = np.asarray(p, dtype=np.float64)
    return np.asarray(q, dtype=np.float64) + p @ np.asarray(lo, dtype=np.float64), p * np.asarray(span)[None, :]


def linear_to_physical(
    c: np.ndarray, p_unit: np.ndarray, lo: np.ndarray, span: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The inverse of :func:`linear_to_unit`: ``(q, p)`` in the inputs' physical units."""
    p = np.asarray(p_unit, dtype=np.float64) / np.asarray(span, dtype=np.float64)[None, :]
    return np.asarray(c, dtype=np.float64) - p @ np.asarray(lo, dtype=np.float64), p
