"""User options of the design spec: every knob with a documented default.

``None`` means "derive from the model" (range analysis, :mod:`dsgen.quantized.range_analysis`).
An explicit value is checked: one that can overflow, or whose multiplier operands exceed the
DSP48 ports, is refused with a :class:`~dsgen.errors.SpecError` naming the option and the
safe limit.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from dsgen.errors import SpecError

#: MF ROM scalings (option ``mu_normalize``), see :func:`dsgen.quantized.range_analysis.mu_tables`.
MU_NORMALIZE: tuple[str, ...] = ("fit", "max", "none")

#: Accepted range ``(lo, hi)`` of every integer option (of each entry of a tuple option): the
#: one table that :class:`SpecOptions` validates with and the ``dsgen spec`` options are built
#: from, so their help and their checks agree. Range analysis then refuses, within these, any
#: value that can overflow or exceed a DSP port. ``y_bits`` <= 32: y is one AXI word.
INT_RANGES: dict[str, tuple[int, int]] = {
    "input_bits": (1, 16),
    "mu_bits": (1, 64),
    "mu_frac": (0, 64),
    "mu_fit_candidates": (1, 1 << 20),
    "prod_bits": (1, 64),
    "prod_shifts": (0, 64),
    "c_bits": (2, 64),
    "c_int_bits": (-64, 64),
    "y_bits": (2, 32),
    "y_frac": (-64, 96),
    "dsp_a_bits": (2, 64),
    "dsp_b_bits": (2, 64),
}


@dataclass(frozen=True)
class SpecOptions:
    """Options of :func:`dsgen.quantized.build.build_spec`.

    Attributes:
        arch: hardware architecture, a name of the registry :mod:`dsgen.archs`: ``"paper"``, the paper's core
            (product pipeline + sum-of-products module + pipelined divider, one vector at a
            time), or ``"stream"``, fully pipelined (a new vector every clock, adder trees and
            a divider resolving several quotient bits per stage; the same integers per stage).
        input_bits: width ``Wx`` of the unsigned input codes (and address bits of each MF ROM).
        mu_bits: width of each membership degree (unsigned). ``None``: the DSP B port
            (``dsp_b_bits - 1`` = 17 bits for DSP48E1).
        mu_frac: fractional bits of mu. ``None``: ``mu_bits`` (format ``(0,0,mu_bits)``, 1.0
            saturates to ``1 - 2**-mu_bits``). ``mu_bits - 1`` makes 1.0 representable.
        mu_normalize: how the MF ROM words are scaled (``y = N / D`` is unchanged by a common
            factor per input and code): ``"fit"`` (default): the largest word of each input and
            code is near full scale, at the scale (one of ``mu_fit_candidates``) that puts all
            words closest to integers; ``"max"``: the largest word is exactly full scale;
            ``"none"``: the words are the memberships themselves, as in the paper.
        mu_fit_candidates: number of full-scale values ``"fit"`` tries per input and code.
        prod_bits: width of every rule-product stage output ``p_2..p_n`` (int for all stages,
            or a tuple with one width per stage). ``None``: the DSP A port (``dsp_a_bits - 1``).
        prod_shifts: right shifts of the product stages (tuple, one per stage). ``None``:
            derived as the smallest shift that keeps the largest product within ``prod_bits``.
        c_bits: width of the signed consequents (the ``N`` multiplier's B operand).
        c_int_bits: integer bits of the consequents. ``None``: the fewest that hold max|c|.
        y_bits: width of the signed output ``y`` (32: one AXI word).
        y_frac: fractional bits of ``y``. ``None``: the most that keep ``|y| <= max|c|``.
        dsp_a_bits, dsp_b_bits: signed DSP multiplier port widths (DSP48E1: 25 x 18).
        arch_params: values for the architecture's own parameters (``None``: its defaults;
            e.g. ``{"sop_fan_in": 3}`` for ``stream``), see :class:`dsgen.archs.Architecture`.
        interface: the top's bus interface, ``"axilite"`` (AXI4-Lite, the default) or ``"axis"``
            (AXI4-Stream, architectures of initiation interval 1), see
            :data:`dsgen.quantized.design.INTERFACES`.
        share_premises: where every network has the same MF ROMs (a multi-output FIS) and the
            architecture builds it (:data:`dsgen.quantized.design.SHARED_ARCHS`), one premise
            datapath for all outputs (spec field ``shared_premises``); ``False``: one core per network.
    """

    arch: str = "paper"
    input_bits: int = 8
    mu_bits: int | None = None
    mu_frac: int | None = None
    mu_normalize: str = "fit"
    mu_fit_candidates: int = 1024
    prod_bits: int | tuple[int, ...] | None = None
    prod_shifts: tuple[int, ...] | None = None
    c_bits: int = 18
    c_int_bits: int | None = None
    y_bits: int = 32
    y_frac: int | None = None
    dsp_a_bits: int = 25
    dsp_b_bits: int = 18
    arch_params: dict[str, int] | None = None
    interface: str = "axilite"
    share_premises: bool = True

    def __post_init__(self) -> None:
        from dsgen import archs
        from dsgen.quantized.design import check_interface

        if self.arch not in archs.names():
            raise SpecError(f"option arch={self.arch!r}: expected one of {list(archs.names())}")
        archs.get(self.arch).resolve_params(self.arch_params)  # unknown or out-of-range parameters
        try:
            check_interface(self.interface, self.arch)
        except SpecError as exc:
            raise SpecError(f"option {exc.bare_message}") from None
        if self.mu_normalize not in MU_NORMALIZE:
            raise SpecError(f"option mu_normalize={self.mu_normalize!r}: expected one of {list(MU_NORMALIZE)}")
        if isinstance(self.prod_bits, list):
            object.__setattr__(self, "prod_bits", tuple(self.prod_bits))
        if isinstance(self.prod_shifts, list):
            object.__setattr__(self, "prod_shifts", tuple(self.prod_shifts))
        if self.prod_shifts is not None and not isinstance(self.prod_shifts, tuple):
            raise SpecError(f"option prod_shifts={self.prod_shifts!r}: expected a list of integers, one per stage")
        optional = {f.name for f in fields(self) if f.default is None}
        for name in INT_RANGES:
            value = getattr(self, name)
            if value is None and name in optional:
                continue
            for v in value if isinstance(value, tuple) else (value,):
                _int_range(name, v)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (tuples as lists), for reports and JSON."""
        d = asdict(self)
        if d["interface"] == "axilite":  # the default is left out (earlier reports keep their bytes)
            del d["interface"]
        if d["share_premises"]:  # likewise
            del d["share_premises"]
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "SpecOptions":
        """Build options from a dict, refusing unknown keys with a clear error."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise SpecError(f"unknown spec option(s) {unknown}; expected some of {sorted(known)}")
        return cls(**d)


def _int_range(name: str, value: Any) -> None:
    """Refuse *value* of option *name* outside ``INT_RANGES[name]`` (:class:`SpecError`)."""
    lo, hi = INT_RANGES[name]
    if isinstance(value, bool) or not isinstance(value, int):
        raise SpecError(f"option {name}={value!r}: expected an integer in {lo}..{hi}")
    if not lo <= value <= hi:
        raise SpecError(f"option {name}={value}: expected {lo}..{hi}")
