"""Fixed-point formats in the manner of Enclustra's en_cl_fix: ``FixFormat(signed, int_bits, frac_bits)``.

A format ``(S, I, F)`` holds ``S + I + F`` bits; a stored integer ``k`` stands for the real
value ``k * 2**-F``. ``S`` is 1 for two's complement, 0 for unsigned. ``I`` may be negative
(for values known to be far below 1) and ``F`` may be negative (for values known to be large).
"""

from __future__ import annotations

from dataclasses import dataclass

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
