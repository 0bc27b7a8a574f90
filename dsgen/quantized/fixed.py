"""Fixed-point formats in the manner of Enclustra's en_cl_fix: ``FixFormat(signed, int_bits, frac_bits)``.

A format ``(S, I, F)`` holds ``S + I + F`` bits; a stored integer ``k`` stands for the real
value ``k * 2**-F``. ``S`` is 1 for two's complement, 0 for unsigned. ``I`` may be negative
(for values known to be far below 1) and ``F`` may be negative (for values known to be large).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np


@dataclass(frozen=True, order=True)
class FixFormat:
    signed: int
    int_bits: int
    frac_bits: int

    def __post_init__(self) -> None:
        if self.signed not in (0, 1):
            raise ValueError("signed must be 0 or 1")
        if self.width <= 0:
            raise ValueError(f"format {self} has no bits")

    @property
    def width(self) -> int:
        return self.signed + self.int_bits + self.frac_bits

    @property
    def min_int(self) -> int:
        """Smallest stored integer."""
        return -(1 << (self.width - 1)) if self.signed else 0

    @property
    def max_int(self) -> int:
        """Largest stored integer."""
        return (1 << (self.width - 1)) - 1 if self.signed else (1 << self.width) - 1

    @property
    def max_value(self) -> float:
        return self.max_int * 2.0**-self.frac_bits

    @property
    def min_value(self) -> float:
        return self.min_int * 2.0**-self.frac_bits

    def fits(self, ints: np.ndarray | int) -> bool:
        """True when every stored integer in *ints* is representable."""
        a = np.asarray(ints)
        return bool(a.size == 0 or (a.min() >= self.min_int and a.max() <= self.max_int))

    def to_dict(self) -> dict[str, int]:
        return {"signed": self.signed, "int_bits": self.int_bits, "frac_bits": self.frac_bits}

    def __str__(self) -> str:
        return f"({self.signed},{self.int_bits},{self.frac_bits})"


class FixRound(str, Enum):
    """Rounding rules, in the manner of en_cl_fix's ``FixRound``: the spec names one per stage
    (``input_rounding``, ``mu_rounding``, ``prod_rounding``, ``c_rounding``, ``div_rounding``)
    and the integer code applies it through :meth:`to_int` (a real value to an integer) or
    :meth:`shift_right` (an integer divided by ``2**s``)."""

    HALF_UP = "round_half_up"  # floor(x + 1/2)
    HALF_AWAY = "round_half_away"  # to nearest, ties away from zero
    FLOOR = "floor"  # toward minus infinity (an arithmetic shift right)
    TRUNC_ZERO = "trunc_zero"  # toward zero (sign-magnitude truncation)

    def to_int(self, x: np.ndarray | float) -> np.ndarray:
        """*x* (float64) rounded to int64 by this rule."""
        a = np.asarray(x, dtype=np.float64)
        if self is FixRound.HALF_UP:
            r = np.floor(a + 0.5)
        elif self is FixRound.HALF_AWAY:
            r = np.sign(a) * np.floor(np.abs(a) + 0.5)
        elif self is FixRound.FLOOR:
            r = np.floor(a)
        else:
            r = np.trunc(a)
        return r.astype(np.int64)

    def shift_right(self, v: np.ndarray, s: int) -> np.ndarray:
        """Integer *v* times ``2**-s`` rounded by this rule (int64; ``s >= 0``)."""
        v = np.asarray(v, dtype=np.int64)
        if s < 0:
            raise ValueError(f"shift {s} < 0")
        if s == 0:
            return v
        if self is FixRound.FLOOR:
            return v >> s
        if self is FixRound.TRUNC_ZERO:
            return np.where(v < 0, -((-v) >> s), v >> s)
        half = np.int64(1) << np.int64(s - 1)
        if self is FixRound.HALF_UP:
            return (v + half) >> s
        mag = (np.abs(v) + half) >> s  # HALF_AWAY
        return np.where(v < 0, -mag, mag)


class FixSaturate(str, Enum):
    """What happens when a value leaves its format (``input_saturation``, ``mu_saturation``,
    ``y_saturation``): clamp to ``min_int..max_int``, or nothing, because range analysis proved
    that it cannot happen (then a value outside is an error, not a silent wrap)."""

    SATURATE = "saturate"
    NONE_NEEDED = "none_needed"

    def apply(self, v: np.ndarray, fmt: FixFormat) -> np.ndarray:
        """*v* (int64) within *fmt* by this rule."""
        v = np.asarray(v, dtype=np.int64)
        if self is FixSaturate.SATURATE:
            return np.clip(v, fmt.min_int, fmt.max_int)
        if not fmt.fits(v):
            raise ValueError(f"a value outside {fmt} where range analysis proved none can be")
        return v


#: The rounding and saturation of every stage of dsgen's datapath (docs/datapath.md), the one
#: table that the spec records (its ``*_rounding`` / ``*_saturation`` fields), the table builds
#: (:mod:`dsgen.quantized.range_analysis`) and the reference (:mod:`dsgen.reference`) apply, and the
#: VHDL and C implement. A spec naming another rule is refused (no template implements it).
DATAPATH_RULES: dict[str, FixRound | FixSaturate] = {
    "input_rounding": FixRound.HALF_UP,  # x in [0, 1] -> code (PS side, C and Python)
    "input_saturation": FixSaturate.SATURATE,
    "mu_rounding": FixRound.HALF_UP,  # MF ROM words (table build)
    "mu_saturation": FixSaturate.SATURATE,
    "prod_rounding": FixRound.FLOOR,  # p_k = (p_(k-1) * mu_k) >> s_k (rule_product)
    "c_rounding": FixRound.HALF_AWAY,  # consequent ROM words (table build)
    "div_rounding": FixRound.TRUNC_ZERO,  # the restoring divider's quotient
    "y_saturation": FixSaturate.SATURATE,  # a quotient beyond y_fmt clamps
}
