"""The parts of an architecture entry (:class:`Architecture`) and the checks they share."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, Mapping, Sequence, Union

from dsgen.errors import SpecError

if TYPE_CHECKING:  # pragma: no cover
    from dsgen.quantized.design import DesignSpec, StageLatency
    from dsgen.reference import ArchStages


@dataclass(frozen=True)
class Schedule:
    """Cycle numbers of the controller's outputs (start accepted in cycle 0)."""

    t_rst: int
    t_mult: int
    t_prod: int
    n_ce: int
    t_div: int
    latency_core: int


@dataclass(frozen=True)
class TemplateSet:
    """The VHDL templates of one architecture, in compile order, and its synthesis top.

    ``package`` is rendered to ``<design>_pkg.vhd``; each ``entities`` item to
    ``<name>.vhd``; each ``testbenches`` item to ``tb/<name>.vhd`` (a template in a subfolder
    keeps only its file name). Templates shared by several architectures are simply listed by
    each (``mf_rom``, ``argmax``, the package, the AXI top, the testbenches).
    """

    package: str
    entities: tuple[str, ...]
    testbenches: tuple[str, ...]
    top: str

    @property
    def testbench_entities(self) -> tuple[str, ...]:
        """The testbench entity names (a template in a subfolder is named by its file)."""
        return tuple(t.rsplit("/", 1)[-1] for t in self.testbenches)


#: A package constant's value: one integer or a vector of them.
ConstantValue = Union[int, tuple[int, ...]]


@dataclass(frozen=True)
class ConstantSpec:
    """An integer constant an architecture adds to the design package, language-neutral.

    ``kind``: ``"positive"`` (>= 1), ``"natural"`` (>= 0), ``"integer"`` or ``"vector"`` (a
    tuple of integers); the writers map it to their types.
    """

    name: str
    kind: str
    value: ConstantValue
    comment: str = ""

    def __post_init__(self) -> None:
        if self.kind not in ("positive", "natural", "integer", "vector"):
            raise SpecError(f"constant {self.name}: unknown kind {self.kind!r}")
        if (self.kind == "vector") != isinstance(self.value, tuple):
            raise SpecError(f"constant {self.name}: a vector needs a tuple value and only a vector has one")


@dataclass(frozen=True)
class Architecture:
    """Everything one hardware architecture decides.

    Attributes:
        name: the ``--arch`` value and ``spec.arch``.
        config_id: the CONFIG register's ``arch`` field (0..15).
        summary: one line for help texts.
        params: the architecture's own parameters and their defaults (``spec.arch_params``
            holds the values used, so they are hashed; options may override them).
        latency: ``(n_inputs, n_rules, div_quotient_bits, params) -> StageLatency``.
        initiation_interval: ``latency_cycles -> cycles between accepted vectors``.
        schedule: ``spec -> Schedule`` of the controller (checks the spec's latencies).
        templates: the VHDL templates and the synthesis top.
        constants: ``spec -> (title, constants)`` the package gets beyond the shared ones
            (None: none).
        reference: ``() -> ArchStages``, the reference's stage functions (the integers of
            every stage; architectures that compute the same integers share them).
        streaming_testbench: the testbench (of ``templates.testbenches``) that feeds one
            vector per cycle and measures the initiation interval ("" if none).
        check_params: ``params -> None``, refuses values the templates cannot build.
        cores_latency: ``(n_inputs, n_mfs, div_quotient_bits, n_cores, params, rules[, ops][, shared=True])
            -> StageLatency`` for an architecture whose latency depends on the number of cores
            (units shared between cores, e.g. ``serial``); when set it replaces ``latency``
            (None: ``latency`` decides). Read through :meth:`stage_latency`.
        optional_params: parameters added after specs were published, with their defaults:
            ``spec.arch_params`` holds one only when it is not at its default (so earlier
            specs keep their JSON and hash); ``params`` and ``check_params`` see them all.
        param_ranges: the values each parameter takes, ``(lowest, highest)``, checked by
            :meth:`resolve_params` before ``check_params`` (which checks what depends on
            several parameters or on the spec) and listed by :meth:`describe_params`.
        param_names: named values of a parameter (the name at index ``i`` means ``i``):
            ``--arch-param pipeline=deep`` (``stream``).
        param_presets: ``{param: {value: {other: default}}}``: a value of one parameter that
            changes the defaults of others (the deep pipeline's fan-in and divider steps);
            :meth:`parse_params` fills them in unless they are given.
    """

    name: str
    config_id: int
    summary: str
    params: Mapping[str, int]
    latency: Callable[[int, int, int, Mapping[str, int]], "StageLatency"]
    initiation_interval: Callable[[int], int]
    schedule: Callable[["DesignSpec"], Schedule]
    templates: TemplateSet
    reference: Callable[[], "ArchStages"]
    constants: Callable[["DesignSpec"], tuple[str, tuple[ConstantSpec, ...]]] | None = None
    streaming_testbench: str = ""
    check_params: Callable[[Mapping[str, int]], None] = field(default=lambda params: None)
    cores_latency: Callable[..., "StageLatency"] | None = None
    optional_params: Mapping[str, int] = field(default_factory=dict)
    param_ranges: Mapping[str, tuple[int, int]] = field(default_factory=dict)
    param_names: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    param_presets: Mapping[str, Mapping[int, Mapping[str, int]]] = field(default_factory=dict)

    def stage_latency(
        self,
        *,
        n_inputs: int,
        n_mfs: int,
        div_quotient_bits: int,
        n_cores: int,
        params: Mapping[str, int],
        n_rules: int | None = None,
        rules: Sequence[Sequence[int]] | None = None,
        ops: Sequence[str] | None = None,
        shared: bool = False,
    ) -> "StageLatency":
        """The stage latencies of a design: ``cores_latency`` when the architecture has one,
        else ``latency`` (which does not depend on the number of cores); *n_rules* and *rules*
        (the table of each input in each rule) of a rule list (``docs/rules.md``; default the
        grid of ``n_mfs**n_inputs`` rules); *ops* each rule's stage op where the rules' ops differ
        (OR rules; ``None``: one op for every rule); *shared*: the cores share their premises (spec
        field ``shared_premises``)."""
        if self.cores_latency is not None:
            if shared:
                return self.cores_latency(n_inputs, n_mfs, div_quotient_bits, n_cores, params, rules, ops, shared=True)
            if ops is not None:
                return self.cores_latency(n_inputs, n_mfs, div_quotient_bits, n_cores, params, rules, ops)
            return self.cores_latency(n_inputs, n_mfs, div_quotient_bits, n_cores, params, rules)
        return self.latency(n_inputs, n_mfs**n_inputs if n_rules is None else n_rules, div_quotient_bits, params)

    def resolve_params(self, overrides: Mapping[str, int] | None) -> dict[str, int]:
        """The defaults with *overrides* applied; unknown names and non-integers refused; an
        optional parameter (:attr:`optional_params`) at its default is left out."""
        out = {**self.params, **self.optional_params}
        for key, value in (overrides or {}).items():
            if key not in out:
                known = ", ".join(sorted(out)) or "none"
                raise SpecError(f"architecture {self.name} has no parameter {key!r} (its parameters: {known})")
            if isinstance(value, bool) or not isinstance(value, int):
                raise SpecError(f"architecture {self.name}: parameter {key} must be an integer, got {value!r}")
            out[key] = value
        for key, value in out.items():
            if key in self.param_ranges and not self.param_ranges[key][0] <= value <= self.param_ranges[key][1]:
                raise SpecError(f"{self.name} parameter {key}={value}: expected {self._values_text(key)}")
        self.check_params(out)
        return {k: v for k, v in sorted(out.items()) if self.optional_params.get(k, v + 1) != v}

    def _values_text(self, key: str) -> str:
        names = self.param_names.get(key)
        if names:
            return " or ".join(f"{i} ({n})" for i, n in enumerate(names))
        if key in self.param_ranges:
            lo, hi = self.param_ranges[key]
            return f"{lo}..{hi}"
        return "an integer"

    def describe_params(self) -> str:
        """Every parameter with its values and default, one line: ``sop_fan_in=2..16 (default
        4), ...`` (``none`` for an architecture without parameters)."""
        parts = []
        for key, default in {**self.params, **self.optional_params}.items():
            names = self.param_names.get(key)
            values = "|".join(names) if names else self._values_text(key)
            shown = names[default] if names and 0 <= default < len(names) else default
            parts.append(f"{key}={values} (default {shown})")
        return ", ".join(parts) or "none"

    def parse_params(self, items: Sequence[str], *, option: str = "--arch-param") -> dict[str, int]:
        """The overrides of ``KEY=VALUE`` strings (``--arch-param``): each key one of the
        architecture's parameters, each value an integer or one of the parameter's names
        (:attr:`param_names`); the defaults a value implies (:attr:`param_presets`) are added
        for the keys not given. The values are checked by :meth:`resolve_params`.

        Raises:
            SpecError: a malformed item, an unknown key (naming the valid ones and their
                values), a key given twice with different values, or a bad value.
        """
        known = {**self.params, **self.optional_params}
        out: dict[str, int] = {}
        for item in items:
            key, sep, text = (part.strip() for part in item.partition("="))
            if not sep or not key or not text:
                raise SpecError(f"{option} {item!r}: expected KEY=VALUE (arch {self.name}: {self.describe_params()})")
            if key not in known:
                raise SpecError(
                    f"{option} {item}: architecture {self.name} has no parameter {key!r} "
                    f"(its parameters: {self.describe_params()})"
                )
            names = self.param_names.get(key, ())
            if text in names:
                value = names.index(text)
            else:
                try:
                    value = int(text, 10)
                except ValueError:
                    raise SpecError(f"{option} {item}: {key} takes {self._values_text(key)}, not {text!r}") from None
            if key in out and out[key] != value:
                raise SpecError(f"{option}: {key} given twice ({out[key]} and {value}); give it once")
            out[key] = value
        for key, value in list(out.items()):
            for other, default in self.param_presets.get(key, {}).get(value, {}).items():
                out.setdefault(other, default)
        self.resolve_params(out)  # the values: one message naming the parameter
        return out

    def param(self, params: Mapping[str, int], name: str) -> int:
        """Parameter *name* of a spec's *params* (an optional one at its default when left out)."""
        return params[name] if name in params else self.optional_params[name]


def check_schedule(spec: "DesignSpec", sched: Schedule, *, product_cycles: int = 1) -> Schedule:
    """The checks every schedule shares: the product stages take ``max(n - 1, 1)`` cycles
    (``product_cycles`` each, when there is a product) and the schedule ends where the spec's
    core latency does."""
    lat = spec.latency
    if lat.rule_product != (product_cycles * (spec.n_inputs - 1) if spec.n_inputs > 1 else 1):
        raise SpecError(f"rule_product latency {lat.rule_product} != {product_cycles} * (n - 1) (1 for n = 1)")
    if sched.latency_core != lat.core:
        raise SpecError(f"schedule gives {sched.latency_core} core cycles, the spec {lat.core}")
    return sched


def pipeline_schedule(spec: "DesignSpec", *, product_cycles: int = 1) -> Schedule:
    """The schedule of a core whose stages follow each other: mu valid after the ROM, w after
    the products (``product_cycles`` per product), N and D after the sums, y after the divider
    (``paper`` and ``stream``)."""
    lat = spec.latency
    t_mult = lat.mf_rom  # mu valid
    t_prod = t_mult + lat.rule_product  # w valid: products stored
    t_div = t_prod + lat.sum_of_products  # N, D valid: the divider samples them
    return check_schedule(
        spec,
        Schedule(
            t_rst=0,
            t_mult=t_mult,
            t_prod=t_prod,
            n_ce=lat.sum_of_products,
            t_div=t_div,
            latency_core=t_div + lat.divider,
        ),
        product_cycles=product_cycles,
    )
