"""Test vectors, their file formats, the AXI script, and the stage comparison (no simulator)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from dsgen import reference
from dsgen.errors import DsgenError, ToolError
from dsgen.fidelity import trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.verify import compare as cmp
from dsgen.verify.vectors import KINDS, axi_script, make_vectors, twos, vectors_text


@pytest.fixture(scope="module")
def spec():
    return build_spec(trained_like_cores(), np.zeros(3), np.ones(3))


def test_vectors_special_kinds_first_then_random(spec):
    vs = make_vectors(spec, 500, seed=3)
    assert len(vs) == 500 and vs.codes.shape == (500, 3)
    assert len({tuple(r) for r in vs.codes}) == 500  # no duplicates
    order = [KINDS.index(k) for k in vs.kinds]
    assert order == sorted(order)
    corners = {tuple(r) for r in itertools.product((0, 255), repeat=3)}
    assert {tuple(r) for r, k in zip(vs.codes, vs.kinds) if k == "corner"} == corners
    assert vs.counts()["min_d"] > 0 and vs.counts()["mf_centre"] > 0 and vs.counts()["random"] > 0


def test_vectors_are_reproducible_and_seeded(spec):
    a, b, c = make_vectors(spec, 300, seed=1), make_vectors(spec, 300, seed=1), make_vectors(spec, 300, seed=2)
    assert np.array_equal(a.codes, b.codes)
    assert not np.array_equal(a.codes, c.codes)


def test_min_d_vectors_have_the_smallest_d(spec):
    vs = make_vectors(spec, 2000, seed=0)
    kinds = np.array(vs.kinds)
    for k, tr in enumerate(vs.expected.cores):
        assert tr.d[kinds == "min_d"].min() <= tr.d[kinds == "random"].min()


def test_expected_values_are_the_reference(spec):
    vs = make_vectors(spec, 50)
    ref = reference.accelerator(spec, vs.codes)
    assert np.array_equal(vs.expected.y, ref.y) and np.array_equal(vs.expected.cls, ref.cls)


def test_few_vectors_keep_the_corners(spec):
    vs = make_vectors(spec, 5)
    assert vs.kinds == ("corner",) * 5


@pytest.mark.parametrize("bad", [0, -3, 2.5, True])
def test_bad_vector_count(spec, bad):
    with pytest.raises(DsgenError):
        make_vectors(spec, bad)


def test_vectors_file_round_trip(spec):
    vs = make_vectors(spec, 40)
    y, cls = cmp.parse_vectors_expected(spec, vectors_text(spec, vs))
    assert np.array_equal(y.astype(np.int64), vs.expected.y) and np.array_equal(cls, vs.expected.cls)
    assert twos(-1, 4) == "1111" and twos(5, 4) == "0101"


def test_axi_script_checks_every_constant_register_and_slverr(spec):
    script = axi_script(spec, np.array([[0, 0, 0], [255, 10, 128]]))
    lines = script.splitlines()
    for reg in spec.regmap:
        if reg.constant:
            assert f"R {reg.offset} {reg.reset:08X} FFFFFFFF 0" in lines
    assert any(ln.startswith("R ") and ln.endswith(" 2") for ln in lines)  # unmapped read
    assert any(ln.startswith("W ") and ln.endswith(" 2") for ln in lines)  # unmapped / RO write
    assert f"T {spec.latency_cycles + 1}" in lines
    ref = reference.accelerator(spec, np.array([[255, 10, 128]]))
    assert f"R {spec.regmap['OUTPUT_2'].offset} {int(ref.y[0, 2]) & 0xFFFFFFFF:08X} FFFFFFFF 0" in lines


# ---- comparison on results formatted like tb_accelerator's ------------------------------------
def _hex(words, width: int) -> str:
    v = 0
    for i, w in enumerate(words):
        v |= (int(w) & ((1 << width) - 1)) << (i * width)
    total = width * len(words)
    return format(v, f"0{(total + 3) // 4}X")


def results_text(spec, trace) -> str:
    """What a correct tb_accelerator writes for *trace*."""
    lines = []
    for v in range(len(trace.cls)):
        parts = [str(spec.latency_cycles), str(int(trace.cls[v]))]
        for tr in trace.cores:
            parts += [
                _hex(tr.mu[v].reshape(-1), spec.mu_fmt.width),
                _hex(tr.w[v], spec.w_fmt.width),
                _hex([tr.n[v]], spec.n_fmt.width),
                _hex([tr.d[v]], spec.d_fmt.width),
                _hex([tr.y[v]], spec.y_fmt.width),
                str(int(tr.dz[v])),
            ]
        lines.append(" ".join(parts))
    lines.append(f"end {len(trace.cls)} 0")
    return "\n".join(lines) + "\n"


def test_compare_accepts_the_reference_and_finds_the_first_stage(spec):
    vs = make_vectors(spec, 30)
    text = results_text(spec, vs.expected)
    sim = cmp.parse_results(spec, text)
    ok = cmp.compare(spec, vs.codes, vs.expected, sim)
    assert ok.mismatches == 0 and ok.first is None and ok.latency_cycles == spec.latency_cycles
    # a w word of core 2 in vector 7 and a y word in vector 3: the first vector (3) is reported
    sim.w[7, 2, 11] += 1
    sim.y[3, 0] -= 2
    bad = cmp.compare(spec, vs.codes, vs.expected, sim)
    assert bad.mismatches == 2
    assert (bad.first.vector, bad.first.stage, bad.first.core) == (3, "y", 0)
    assert bad.stage_mismatches["w"] == 1 and bad.stage_mismatches["y"] == 1
    # within one vector, the earliest stage wins
    sim.mu[3, 1, 2, 0] ^= 1
    first = cmp.compare(spec, vs.codes, vs.expected, sim).first
    assert (first.stage, first.core, first.where) == ("mu", 1, "input 2 MF 0")


def test_compare_reports_latency_and_class(spec):
    vs = make_vectors(spec, 10)
    sim = cmp.parse_results(spec, results_text(spec, vs.expected))
    sim.cycles[4] += 1
    comp = cmp.compare(spec, vs.codes, vs.expected, sim)
    assert comp.first.stage == "latency" and comp.latency_cycles is None
    sim.cycles[4] -= 1
    sim.cls[2] = 1 + sim.cls[2] % 3
    assert cmp.compare(spec, vs.codes, vs.expected, sim).first.stage == "class"


def test_truncated_or_garbled_results_are_tool_errors(spec):
    vs = make_vectors(spec, 5)
    text = results_text(spec, vs.expected)
    with pytest.raises(ToolError, match="did not finish"):
        cmp.parse_results(spec, text.rsplit("end", 1)[0])
    with pytest.raises(ToolError, match="unreadable"):
        cmp.parse_results(spec, text.replace(text.split()[2], "UUUU", 1))
