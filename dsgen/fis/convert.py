"""dsgen models to MATLAB FIS and back.

**Export** (:func:`fis_from_model`): one Sugeno :class:`~dsgen.fis.model.FisModel` per ANFIS
of a model, taking the PHYSICAL inputs (the features before normalization): input ``i`` has
``Range = [norm_lo_i, norm_hi_i]`` and the generalized bells are moved from the normalized
axis to the physical one, ``gbellmf [a * span, b, e * span + lo]`` (``span = hi - lo``), so
that ``evalfis(fis, x)`` equals dsgen's float evaluation of the network at
``(x - lo) / span`` (to rounding, ~1e-15). The rules are the grid in dsgen's order (last
input fastest, MATLAB genfis order), one constant output MF per rule, ``prod`` AND,
``wtaver``. The output range is symmetric, ``[-max|c|, max|c|]``: its midpoint 0 is what
MATLAB returns when no rule fires, and what dsgen's float model and divider return for D = 0.

A network whose MFs are given by type (``AnfisParams.mfs``, any MATLAB type) is exported
the same way, each MF's parameters moved from the unit axis to the physical one
(:func:`dsgen.fis.mf.from_unit`); a network that names its output (``output``) keeps that
name and range.

A grid ANFIS as ``dsgen anfis fit`` trains it (:func:`fis_from_grid`: any MF types, any number
of MFs per input, constant or first-order ``linear`` outputs, on the physical axes) is exported
as MATLAB's ``genfis``/``anfis`` write such a system.

**Import** (:func:`model_from_fis`): a dsgen ``model.json`` (kind generic) from one or more
FIS for what the model format and every hardware architecture build (:data:`SUPPORTED`, which
every refusal quotes): input MFs of any MATLAB type (:mod:`dsgen.fis.mf`, mixed freely across
inputs and MFs), 1 to 15 MFs per input (:data:`dsgen.limits.MFS_RANGE`, a different count per
input) on 1 to 8 inputs (:data:`dsgen.limits.INPUTS_RANGE`), the full grid or a rule list (AND
and OR rules, MF index 0 for an unused input, negative for NOT, any weight in [0, 1]; a probor
OR rule of weight 0 is refused: it never fires), every AND method (``prod``, ``min``), OR
method (``max``, ``probor``) and defuzzification (``wtaver``, ``wtsum``) of
:mod:`dsgen.fis.model`, constant or first-order ``linear`` output MFs (``model.json`` keeps a
linear MF's ``[p1 .. pn q]`` as read: ``c`` the ``q`` and ``p`` the ``p1 .. pn`` of each rule,
physical units; an output with both kinds writes a constant ``q`` as ``[0 .. 0 q]``; the export
writes them back as read). A grid of equal MF counts with prod AND, wtaver, AND rules of weight
1 and no NOT or unused input is kept as a grid; anything else becomes a rule list
(``docs/rules.md``). Each output of each FIS becomes one network (a model holds 1 to 16:
:data:`dsgen.model_file.NETWORKS_RANGE`; all must share the inputs' names and ranges), which
records the output's name and range. Anything else is refused with a
:class:`~dsgen.fis.errors.FisError` that names the feature and quotes :data:`SUPPORTED`.

A FIS whose input MFs are all ``gbellmf`` becomes bells ``a, b, e`` (the form dsgen's trainer
writes); any other FIS becomes MFs by type (``mfs``), each moved to the unit axis with
:func:`dsgen.fis.mf.to_unit`. The import divides by the span, so ``import(export(model))``
gives the networks back to within an ulp or two of ``a`` and ``e`` (``b`` and ``c`` exactly;
the physical scaling is not invertible bit for bit in binary floating point) and, as the tests
check, the identical quantized design (spec hash).

Where no rule fires (``D = 0``), MATLAB returns the midpoint of the output's range, and so do
dsgen's float evaluation of a FIS and the hardware (spec field ``y_dz``, from the output ranges
the model records; :func:`unfired_codes` lists the codes of a grid where it happens). What the
imported model cannot carry: the planes of the driving-style application (an
imported model gets constant planes, THW* everywhere).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Sequence

import numpy as np

from dsgen import __version__
from dsgen.anfis.params import AnfisParams, UnitMf, linear_to_physical, linear_to_unit
from dsgen.features import Premises
from dsgen.fis.errors import FisError, MfParamError
from dsgen.fis.mf import MF_TYPES, from_unit, to_unit
from dsgen.fis.model import (
    AndMethod,
    Connective,
    DefuzzMethod,
    FisModel,
    MembershipFunction,
    OrMethod,
    Rule,
    Variable,
)
from dsgen.fis.writer import fis_text
from dsgen.io_util import sha256_bytes
from dsgen.limits import INPUTS_RANGE, MFS_RANGE
from dsgen.model_file import (
    BOUNDS,
    MAX_RULES,
    MF_ROLE_BOUNDS,
    MIN_NORM_SPAN,
    NETWORKS_RANGE,
    SCHEMA,
    SCHEMA_VERSION,
    TrainedModel,
    model_from_dict,
)

__all__ = [
    "fis_from_grid",
    "fis_from_network",
    "fis_from_model",
    "network_from_fis",
    "default_classifier",
    "model_document",
    "model_from_fis",
    "unfired_codes",
]

#: What the hardware generator builds today (named in every refusal and in ``dsgen fis import
#: --help``), from the limits and the FIS methods themselves: every shipped architecture builds each
#: (``dsgen.quantized.design`` OR_ARCHS, MIN_ARCHS, WTSUM_ARCHS, LINEAR_ARCHS).
SUPPORTED = (
    f"inputs with MFs of any MATLAB type ({', '.join(MF_TYPES)}), "
    f"1..{MFS_RANGE[1]} MFs on each of {INPUTS_RANGE[0]}..{INPUTS_RANGE[1]} inputs, a grid rule base or a rule list "
    "(AND and OR rules with weights, MF index 0 for an unused input, negative for NOT), "
    f"{' or '.join(m.value for m in AndMethod)} AND, {' or '.join(m.value for m in OrMethod)} OR, "
    f"{' or '.join(m.value for m in DefuzzMethod)}, constant or linear outputs, "
    f"{NETWORKS_RANGE[0]}..{NETWORKS_RANGE[1]} networks in all (one per output of each FIS)"
)


def _safe_name(text: str) -> str:
    cleaned = "".join(c if c.isprintable() and c != "'" else "_" for c in text).strip()
    return cleaned or "fis"


def fis_from_network(
    params: AnfisParams,
    names: Sequence[str],
    norm_lo: Sequence[float] | np.ndarray,
    norm_hi: Sequence[float] | np.ndarray,
    *,
    name: str,
    output_name: str = "output",
    output_range: tuple[float, float] | None = None,
    physical: tuple[np.ndarray, np.ndarray] | None = None,
) -> FisModel:
    """The Sugeno FIS of one ANFIS over physical inputs (module doc); *output_range* default
    ``[-max|c|, max|c|]`` (first order: ``max |q| + sum_i |p_i| max(|lo_i|, |hi_i|)``). A first-order
    network's ``linear`` MFs are *physical* ``(q, p)`` where given (the model file's exact values),
    else computed from its unit-axis consequents."""
    inputs = []
    for i, row in enumerate(params.unit_mfs()):
        lo, hi = float(norm_lo[i]), float(norm_hi[i])
        span = hi - lo
        mfs = []
        for j, mf in enumerate(row):
            if params.is_gbell:  # the bell's own arithmetic, as every export before MFs by type
                phys: tuple[float, ...] = (
                    float(params.a[i, j]) * span,
                    float(params.b[i, j]),
                    float(params.e[i, j]) * span + lo,
                )
            else:
                phys = from_unit(mf.type, mf.params, lo, span)
            mfs.append(MembershipFunction(f"in{i + 1}mf{j + 1}", mf.type, phys))
        inputs.append(Variable(_safe_name(names[i]), (lo, hi), tuple(mfs)))
    c = np.asarray(params.c, dtype=np.float64)
    if params.p is None:
        top = float(np.max(np.abs(c))) or 1.0
        out_mfs = tuple(MembershipFunction(f"out1mf{r + 1}", "constant", (float(v),)) for r, v in enumerate(c))
    else:
        lo_a, hi_a = np.asarray(norm_lo, dtype=np.float64), np.asarray(norm_hi, dtype=np.float64)
        q, p = linear_to_physical(c, params.p, lo_a, hi_a - lo_a) if physical is None else physical
        reach = np.maximum(np.abs(lo_a), np.abs(hi_a))
        top = float(np.max(np.abs(q) + np.abs(p) @ reach)) or 1.0
        out_mfs = tuple(
            MembershipFunction(f"out1mf{r + 1}", "linear", (*(float(v) for v in p[r]), float(q[r])))
            for r in range(len(c))
        )
    out_range = (-top, top) if output_range is None else output_range
    ante = params.antecedents()
    weights = np.ones(len(c)) if params.weights is None else params.weights
    conn = np.full(len(c), int(Connective.AND)) if params.connectives is None else params.connectives
    rules = tuple(
        Rule(tuple(int(j) for j in ante[r]), (r + 1,), float(weights[r]), Connective(int(conn[r])))
        for r in range(len(c))
    )
    return FisModel(
        name=_safe_name(name),
        inputs=tuple(inputs),
        outputs=(Variable(_safe_name(output_name), out_range, out_mfs),),
        rules=rules,
        and_method=AndMethod(params.and_method),
        or_method=OrMethod(params.or_method),
        defuzz_method=DefuzzMethod(params.defuzz),
    )


def fis_from_grid(
    types: Sequence[str],
    premises: Sequence[np.ndarray],
    order: str,
    consequents: np.ndarray,
    names: Sequence[str],
    ranges: np.ndarray,
    *,
    name: str,
    output_name: str,
    output_range: tuple[float, float],
    rules: np.ndarray | None = None,
) -> FisModel:
    """The Sugeno FIS of a grid ANFIS on PHYSICAL inputs (:class:`dsgen.anfis.grid.GridAnfis`):
    input ``i`` of range ``ranges[i]`` with ``len(premises[i])`` MFs of type ``types[i]`` (any
    count per input), every MF combination one rule (last input fastest, MATLAB genfis order),
    ``prod`` AND, ``wtaver``, one output MF per rule: ``constant [q]`` (*consequents* ``(R,)``)
    or ``linear [p1 .. pn q]`` (*consequents* ``(R, n + 1)``, physical units), as MATLAB's
    ``genfis`` and ``anfis`` write a first-order system. *rules* ``(R, n)`` (0-based MF indices)
    replaces the grid by a rule list (subtractive clustering's scattered rules, as ``genfis2``)."""
    from dsgen.anfis.grid import grid_rule_indices

    counts = [len(p) for p in premises]
    rng = np.asarray(ranges, dtype=np.float64)
    inputs = tuple(
        Variable(
            _safe_name(names[i]),
            (float(rng[i, 0]), float(rng[i, 1])),
            tuple(
                MembershipFunction(f"in{i + 1}mf{j + 1}", types[i], tuple(float(v) for v in row))
                for j, row in enumerate(premises[i])
            ),
        )
        for i in range(len(counts))
    )
    c = np.asarray(consequents, dtype=np.float64)
    kind = "linear" if order == "linear" else "constant"
    rows = c if kind == "linear" else c[:, None]
    out_mfs = tuple(
        MembershipFunction(f"out1mf{r + 1}", kind, tuple(float(v) for v in row)) for r, row in enumerate(rows)
    )
    idx = grid_rule_indices(counts) if rules is None else np.asarray(rules, dtype=np.int64)
    rule_list = tuple(Rule(tuple(int(j) + 1 for j in idx[r]), (r + 1,), 1.0, Connective.AND) for r in range(len(rows)))
    return FisModel(
        name=_safe_name(name),
        inputs=inputs,
        outputs=(Variable(_safe_name(output_name), output_range, out_mfs),),
        rules=rule_list,
        and_method=AndMethod.PROD,
        or_method=OrMethod.PROBOR,
        defuzz_method=DefuzzMethod.WTAVER,
    )


def fis_from_model(model: TrainedModel) -> list[FisModel]:
    """One FIS per ANFIS of *model*, named ``<model file stem>_cluster<k>`` (output ``cluster<k>``,
    or the network's own output name and range where the model records them).

    A regressor of several outputs (``anfis.classifier: false``) is one FIS of several outputs,
    named ``<model file stem>``, where its networks share the inputs' MFs and the rules (as every
    import of one FIS does): :func:`model_document` reads it back as a regressor, so the round trip
    keeps the spec hash. Networks with MFs of their own stay one FIS each (import them with
    ``--regressor``).
    """
    stem = Path(model.source).stem if model.source and not model.source.startswith("<") else "model"
    each = _fis_per_network(model, stem)
    if model.is_classifier or len(each) < 2:
        return each
    first = each[0]
    same = all(
        (f.inputs, f.and_method, f.or_method, f.imp_method, f.agg_method, f.defuzz_method)
        == (first.inputs, first.and_method, first.or_method, first.imp_method, first.agg_method, first.defuzz_method)
        and [(r.antecedent, r.weight, r.connective) for r in f.rules]
        == [(r.antecedent, r.weight, r.connective) for r in first.rules]
        for f in each[1:]
    )
    if not same:
        return each
    rules = tuple(
        dataclasses.replace(rule, consequent=tuple(f.rules[r].consequent[0] for f in each))
        for r, rule in enumerate(first.rules)
    )
    outputs = tuple(f.outputs[0] for f in each)
    return [dataclasses.replace(first, name=stem, outputs=outputs, rules=rules)]


def _fis_per_network(model: TrainedModel, stem: str) -> list[FisModel]:
    """One FIS of one output per ANFIS of *model* (:func:`fis_from_model`)."""
    names = model.output_names
    ranges = model.output_ranges
    clusters = model.data.get("anfis", {}).get("clusters", [])
    return [
        fis_from_network(
            p,
            model.feature_names,
            model.norm_lo,
            model.norm_hi,
            name=f"{stem}_cluster{k}",
            output_name=f"cluster{k}" if names is None else names[k - 1],
            output_range=None if ranges is None else ranges[k - 1],
            physical=None
            if p.p is None or "p" not in clusters[k - 1]
            else (
                np.asarray(clusters[k - 1]["c"], dtype=np.float64),
                np.asarray(clusters[k - 1]["p"], dtype=np.float64),
            ),
        )
        for k, p in enumerate(model.anfis, 1)
    ]


def _refuse(fis: FisModel, what: str) -> FisError:
    return FisError(f"FIS '{fis.name}': {what} is not yet supported by the hardware generator (it builds: {SUPPORTED})")


def _check_subset(fis: FisModel) -> np.ndarray | None:
    """The rule list of *fis* (``None``: the grid of equal MF counts, every combination once in
    any order, no NOT, no unused input), or a refusal naming the first feature outside the subset."""
    n = fis.n_inputs
    if not INPUTS_RANGE[0] <= n <= INPUTS_RANGE[1]:
        raise _refuse(fis, f"{n} inputs")
    counts = [len(v.mfs) for v in fis.inputs]
    for i, m in enumerate(counts, 1):
        if not 1 <= m <= MFS_RANGE[1]:
            raise _refuse(fis, f"input {i} with {m} MFs")
    for j, var in enumerate(fis.outputs, 1):
        for k, mf in enumerate(var.mfs, 1):
            if mf.type not in ("constant", "linear"):
                raise _refuse(fis, f"output {j} '{var.name}' MF {k} '{mf.name}' of type {mf.type}")
    if not fis.rules or len(fis.rules) > MAX_RULES:
        raise _refuse(fis, f"a rule base of {len(fis.rules)} rules (1..{MAX_RULES})")
    seen: dict[tuple[int, ...], int] = {}
    for r, rule in enumerate(fis.rules, 1):
        if rule.connective != Connective.AND and rule.weight == 0.0 and fis.or_method == OrMethod.PROBOR:
            raise _refuse(fis, f"rule {r}: a probor OR rule of weight 0 (it never fires: leave it out)")
        if any(k == 0 for k in rule.consequent):
            raise _refuse(fis, f"rule {r}: no consequent for an output (index 0)")
        if not any(rule.antecedent):
            raise _refuse(fis, f"rule {r}: a rule that uses no input (every MF index 0)")
        if rule.antecedent in seen:
            raise _refuse(fis, f"rule {r}: the antecedent of rule {seen[rule.antecedent]} again")
        seen[rule.antecedent] = r
    grid = (
        fis.defuzz_method == DefuzzMethod.WTAVER
        and fis.and_method == AndMethod.PROD
        and all(rule.weight == 1.0 and rule.connective == Connective.AND for rule in fis.rules)
        and len(set(counts)) == 1
        and MFS_RANGE[0] <= counts[0]
        and len(fis.rules) == counts[0] ** n
        and all(k > 0 for rule in fis.rules for k in rule.antecedent)
    )
    return None if grid else np.asarray([rule.antecedent for rule in fis.rules], dtype=np.int64)


def _checked(fis: FisModel, what: str, bound: str, values: np.ndarray, where: str) -> np.ndarray:
    rule = BOUNDS[bound]
    for idx in np.ndindex(values.shape):
        if not rule.admits(float(values[idx])):
            raise FisError(
                f"FIS '{fis.name}': {what} {float(values[idx])!r} at {where.format(*[i + 1 for i in idx])} is outside "
                f"what a dsgen model holds ({rule})"
            )
    return values


def _all_gbell(fis: FisModel) -> bool:
    return all(mf.type == "gbellmf" for var in fis.inputs for mf in var.mfs)


def _unit_mfs(fis: FisModel) -> list[list[UnitMf]]:
    """Every input MF of *fis* on its input's unit axis, each parameter within the model file's
    bound of its role (:data:`dsgen.model_file.MF_ROLE_BOUNDS`)."""
    rows = []
    for i, var in enumerate(fis.inputs, 1):
        row = []
        for j, mf in enumerate(var.mfs, 1):
            t = MF_TYPES[mf.type]
            unit = to_unit(mf.type, mf.params, var.lo, var.hi - var.lo)
            for name, role, value in zip(t.param_names, t.roles, unit):
                rule = BOUNDS[MF_ROLE_BOUNDS[role]]
                if not rule.admits(value):
                    raise FisError(
                        f"FIS '{fis.name}': input {i} '{var.name}' MF {j} '{mf.name}': {mf.type} {name} "
                        f"{value!r} on the unit axis of the input (a {role}) is outside what a dsgen model holds "
                        f"({rule})"
                    )
            try:
                row.append(UnitMf(mf.type, unit))
            except MfParamError as exc:  # pragma: no cover - the map is increasing (mf module doc)
                raise FisError(f"FIS '{fis.name}': input {i} MF {j} on the unit axis: {exc.bare_message}") from None
        rows.append(row)
    return rows


def _output_rows(fis: FisModel, output: int) -> tuple[np.ndarray, np.ndarray | None]:
    """The output MF of every rule of *fis* (FIS order) for output *output*: ``q`` ``(R,)`` and, when
    some MF of the output is ``linear``, ``p`` ``(R, n)`` (a constant MF's ``p`` is 0), physical."""
    mfs = fis.outputs[output].mfs
    rows = [mfs[rule.consequent[output] - 1] for rule in fis.rules]
    q = np.asarray([mf.params[-1] for mf in rows], dtype=np.float64)
    _checked(fis, "consequent", "consequent", q, "rule {}")
    if all(mf.type == "constant" for mf in mfs):
        return q, None
    p = np.asarray([mf.params[:-1] if mf.type == "linear" else (0.0,) * fis.n_inputs for mf in rows])
    _checked(fis, "linear coefficient", "consequent", p, "rule {} input {}")
    return q, p


def _rule_order(fis: FisModel, rules: np.ndarray | None) -> np.ndarray:
    """Position of each network rule in the FIS's rule list (the FIS order for a rule list; the
    grid's order, last input fastest, otherwise)."""
    if rules is not None:
        return np.arange(len(fis.rules))
    m = len(fis.inputs[0].mfs)
    place = m ** np.arange(fis.n_inputs - 1, -1, -1)
    order = np.empty(len(fis.rules), dtype=np.int64)
    for r, rule in enumerate(fis.rules):
        order[int(np.dot(np.asarray(rule.antecedent) - 1, place))] = r
    return order


def physical_rows(fis: FisModel, output: int = 0) -> tuple[np.ndarray, np.ndarray | None]:
    """:func:`_output_rows` in the rule order of :func:`network_from_fis` (what ``model.json`` holds)."""
    q, p = _output_rows(fis, output)
    order = _rule_order(fis, _check_subset(fis))
    return q[order], None if p is None else p[order]


def network_from_fis(fis: FisModel, output: int = 0) -> AnfisParams:
    """The ANFIS on normalized inputs of output *output* (0-based) of *fis* (subset: module doc).

    Raises:
        FisError: *fis* is outside the subset, naming the feature; or a parameter is outside
            what a model holds (``model_file.BOUNDS``).
    """
    rules = _check_subset(fis)
    for i, var in enumerate(fis.inputs, 1):
        if not var.hi - var.lo >= MIN_NORM_SPAN:
            raise FisError(f"FIS '{fis.name}': input {i} '{var.name}' range narrower than {MIN_NORM_SPAN:g}")
    q, p = physical_rows(fis, output)
    params = _network_from_fis(fis, rules, q)
    if p is None:
        return params
    lo = np.asarray([v.lo for v in fis.inputs])
    c, p_unit = linear_to_unit(q, p, lo, np.asarray([v.hi for v in fis.inputs]) - lo)
    return dataclasses.replace(params, c=c, p=p_unit)


def _network_from_fis(fis: FisModel, rules: np.ndarray | None, c: np.ndarray) -> AnfisParams:
    """:func:`network_from_fis` with zero-order consequents *c* (the FIS's constant terms, in the
    network's rule order)."""
    n = fis.n_inputs
    if rules is not None:  # a rule list: the FIS's order, MFs by type, the rule weights
        weights = np.asarray([rule.weight for rule in fis.rules], dtype=np.float64)
        _checked(fis, "rule weight", "rule_weight", weights, "rule {}")
        return AnfisParams.from_mfs(
            _unit_mfs(fis),
            c,
            rules,
            None if np.all(weights == 1.0) else weights,
            fis.defuzz_method.value,
            fis.and_method.value,
            np.asarray([int(rule.connective) for rule in fis.rules], dtype=np.int64),
            fis.or_method.value,
        )
    m = len(fis.inputs[0].mfs)
    if not _all_gbell(fis):
        return AnfisParams.from_mfs(_unit_mfs(fis), c)
    a = np.empty((n, m))
    b = np.empty((n, m))
    e = np.empty((n, m))
    for i, var in enumerate(fis.inputs):
        span = var.hi - var.lo
        for j, mf in enumerate(var.mfs):
            pa, pb, pc = mf.params
            a[i, j], b[i, j], e[i, j] = pa / span, pb, (pc - var.lo) / span
    where = "input {} MF {}"
    _checked(fis, "gbellmf a / span", "mf_width", a, where)
    _checked(fis, "gbellmf b", "mf_slope", b, where)
    _checked(fis, "gbellmf (c - lo) / span", "mf_centre", e, where)
    return AnfisParams(a=a, b=b, e=e, c=c)


def _structure_key(p: AnfisParams) -> tuple:
    return (
        p.mf_counts,
        None if p.rules is None else tuple(map(tuple, np.asarray(p.rules).tolist())),
        None if p.weights is None else tuple(np.asarray(p.weights).tolist()),
        p.defuzz,
        p.and_method,
        None if p.connectives is None else tuple(np.asarray(p.connectives).tolist()),
        None if p.connectives is None else p.or_method,
    )


def _structure_fields(p: AnfisParams) -> dict:
    """``n_mfs`` (an integer for equal counts) and, for a rule list, ``rules`` (docs/rules.md)."""
    counts = p.mf_counts
    out: dict = {"n_mfs": counts[0] if len(set(counts)) == 1 else list(counts)}
    if p.rules is not None:
        out["rules"] = np.asarray(p.rules).tolist()
    if p.weights is not None:
        out["rule_weights"] = np.asarray(p.weights).tolist()
    if p.defuzz != "wtaver":
        out["defuzz"] = p.defuzz
    if p.and_method != "prod":
        out["and_method"] = p.and_method
    if p.connectives is not None:  # absent: every rule AND (and the OR method is not used)
        out["rule_connectives"] = np.asarray(p.connectives).tolist()
        out["or_method"] = p.or_method
    return out


def _consequent_fields(params: AnfisParams, physical: tuple[np.ndarray, np.ndarray | None], first_order: bool) -> dict:
    """A network's ``model.json`` object: its MFs (unit axes) and the FIS's own consequents ``c``
    (``q``) and, for a model of first order, ``p`` (physical, as read; 0 for a constant output)."""
    q, p = physical
    out = {**dataclasses.replace(params, c=q, p=None).to_dict(), "c": q.tolist()}
    if first_order:
        out["p"] = (np.zeros((len(q), params.n_inputs)) if p is None else p).tolist()
    return out


def default_classifier(fises: Sequence[FisModel]) -> bool:
    """Whether the import of *fises* is a classifier unless told: two or more FIS of one output
    each (the layout ``dsgen fis export`` writes for a classifier's one-vs-rest networks, so its
    round trip keeps the spec hash). A FIS of several outputs is a regressor of those outputs (their
    largest names nothing); one output is a regressor."""
    return len(fises) >= 2 and all(f.n_outputs == 1 for f in fises)


def model_document(fises: FisModel | Sequence[FisModel], *, classifier: bool | None = None) -> dict:
    """The ``model.json`` document (kind generic) of the networks of *fises* (module doc).

    *classifier*: whether the largest output names the class (the CLASS register); ``None``:
    :func:`default_classifier`. A regressor of two or more networks is written with
    ``anfis.classifier: false``; a classifier leaves the field out (its default).

    Raises:
        FisError: a FIS outside the subset, FIS whose inputs differ, a number of networks
            outside what a model holds (1..16), or a classifier of one network.
    """
    items = [fises] if isinstance(fises, FisModel) else list(fises)
    if not items:
        raise FisError("no FIS given")
    if classifier is None:
        classifier = default_classifier(items)
    first = items[0]
    networks: list[AnfisParams] = []
    physical: list[tuple[np.ndarray, np.ndarray | None]] = []
    outputs: list[dict] = []
    for fis in items:
        if [(v.name, v.range) for v in fis.inputs] != [(v.name, v.range) for v in first.inputs]:
            raise FisError(
                f"FIS '{fis.name}': its inputs (names and ranges) differ from those of FIS '{first.name}'; the "
                f"networks of one model share their inputs"
            )
        networks += [network_from_fis(fis, j) for j in range(fis.n_outputs)]
        physical += [physical_rows(fis, j) for j in range(fis.n_outputs)]
        outputs += [{"name": v.name, "range": [v.lo, v.hi]} for v in fis.outputs]
    structures = {_structure_key(p) for p in networks}
    if len(structures) != 1:
        raise FisError(
            "the FIS have different structures (MFs per input or rule lists); the networks of one model share them"
        )
    first_order = any(p is not None for _, p in physical)  # the networks share the datapath
    lo_n, hi_n = NETWORKS_RANGE
    if not lo_n <= len(networks) <= hi_n:
        raise FisError(
            f"{len(networks)} networks (one per FIS output): a dsgen model holds {lo_n} to {hi_n}; import the "
            f"outputs in several models"
        )
    if classifier and len(networks) < 2:
        raise FisError("a classifier needs two or more outputs (one output is a regressor)")
    regressor = {"classifier": False} if len(networks) >= 2 and not classifier else {}
    thw_star = Premises().thw_star_s
    return {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "dsgen_version": __version__,
        "provenance": {
            "input_source": "fis",
            "fis": [
                {"name": f.name, "outputs": [v.name for v in f.outputs], "sha256": sha256_bytes(fis_text(f).encode())}
                for f in items
            ],
        },
        "features": {
            "names": [v.name for v in first.inputs],
            "norm_lo": [v.lo for v in first.inputs],
            "norm_hi": [v.hi for v in first.inputs],
            "thw_star_s": thw_star,
            "premises": {},
        },
        "anfis": {
            "n_inputs": first.n_inputs,
            **_structure_fields(networks[0]),
            **regressor,
            "clusters": [
                {**_consequent_fields(p, phys, first_order), "output": out}
                for p, phys, out in zip(networks, physical, outputs)
            ],
        },
        "planes": [{"coefficients": [thw_star, 0.0, 0.0], "min_thw_s": thw_star, "points": []} for _ in networks],
    }


def unfired_codes(model: TrainedModel, input_bits: int) -> list[tuple[int, int]]:
    """``(input, code)`` pairs (0-based input) at which every MF of the input is 0 in some
    network of *model*, at *input_bits*: there no rule of the grid fires (``D = 0``)."""
    from dsgen.quantized.range_analysis import code_values

    x = code_values(input_bits)
    found: set[tuple[int, int]] = set()
    for p in model.anfis:
        with np.errstate(over="ignore"):
            mu = p.membership(np.repeat(x[:, None], p.n_inputs, axis=1))  # (Q, n, m)
        dead = ~np.any(mu > 0, axis=2)  # (Q, n)
        found.update((int(i), int(q)) for q, i in zip(*np.nonzero(dead)))
    return sorted(found)


def model_from_fis(
    fises: FisModel | Sequence[FisModel],
    input_bits: int | None = None,
    *,
    source: str = "<fis import>",
    classifier: bool | None = None,
) -> TrainedModel:
    """:func:`model_document` validated as a :class:`TrainedModel`; with *input_bits*, the
    design spec is also built at that input width (so the hardware generator takes it).

    Raises:
        FisError: see :func:`model_document`.
        SpecError: the spec cannot be built at *input_bits*.
    """
    model = model_from_dict(model_document(fises, classifier=classifier), source=source)
    if input_bits is not None:
        from dsgen.quantized.build import spec_from_model
        from dsgen.quantized.options import SpecOptions

        spec_from_model(model, SpecOptions(input_bits=input_bits))
    return model
