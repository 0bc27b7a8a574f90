"""The AXI DMA batch driver of an AXI4-Stream design (spec interface axis), on the host over
the mock DMA (simple mode, PG021 registers) and the bit-exact accelerator model, and
cross-built into the board image: every vector's y, class and dz equal the reference's, the
batch is split into transfers of at most DMA_MAX_VECTORS, and the driver's error paths
(a DMA that never goes idle, a DMASlvErr, a bitstream of another spec) answer as documented."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from dsgen import reference
from dsgen.emit.c import DMA_PROGRAM, emit_c, host_program, render_c
from dsgen.model_file import load_model
from dsgen.quantized.build import spec_from_model
from dsgen.quantized.options import SpecOptions
from dsgen.verify import gcc
from dsgen.verify.vectors import make_vectors

from .test_c_build import require_arm_gcc, require_gcc

pytestmark = pytest.mark.gcc

MODEL = Path(__file__).resolve().parents[2] / "examples" / "vivado_zc702" / "model.json"


@pytest.fixture(scope="module")
def axis_c(tmp_path_factory):
    require_gcc()
    model = load_model(MODEL)
    spec = spec_from_model(model, SpecOptions(arch="stream", interface="axis"))
    out = tmp_path_factory.mktemp("c_axis") / "c"
    emit_c(spec, model, out)
    gcc.build_host(out)
    return spec, model, out


def _run(out: Path, text: str, *flags: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(host_program(out, DMA_PROGRAM)), *flags], input=text, capture_output=True, text=True, timeout=120
    )


def test_dma_batch_is_bit_exact_with_the_reference(axis_c):
    spec, _, out = axis_c
    vectors = make_vectors(spec, 3000, seed=11)
    text = "".join(" ".join(str(int(c)) for c in row) + "\n" for row in vectors.codes)
    p = _run(out, text)
    assert p.returncode == 0, p.stderr
    got = np.array([[int(v) for v in ln.split()] for ln in p.stdout.splitlines()])
    assert got.shape == (3000, 2 + spec.n_cores)
    tr = vectors.expected
    assert np.array_equal(got[:, 0], np.asarray(tr.cls))
    assert np.array_equal(got[:, 2:], np.asarray(tr.y))
    dz = (np.asarray(tr.dz).astype(np.int64) << np.arange(spec.n_cores)).sum(axis=1)
    assert np.array_equal(got[:, 1], dz)
    # 3000 results of 32 bytes fit one transfer of the 23-bit length register
    m = re.search(r"transfers (\d+) beats (\d+)", p.stderr)
    assert m is not None and m.groups() == ("1", "3000")
    # the batch's DMA register accesses (the mock's counters): per transfer the two status clears,
    # DA (+ DA_MSB on the 64-bit host), S2MM_LENGTH, SA (+ SA_MSB), MM2S_LENGTH, and two status
    # reads per poll (the mock completes at once: 1 poll)
    m = re.search(r"polls (\d+)\nbatch reads (\d+) writes (\d+) msb_writes (\d+)", p.stderr)
    assert m is not None, p.stderr
    polls, reads, writes, msb = (int(v) for v in m.groups())
    assert (polls, reads, writes, msb) == (1, 2 * polls, 8, 2)


def test_dma_error_paths(axis_c):
    _, _, out = axis_c
    p = _run(out, "0 0 0\n", "--fault-dma-stuck")
    assert p.returncode == 1 and "batch failed: status 31" in p.stderr  # XST_TIMEOUT
    p = _run(out, "0 0 0\n", "--fault-dma-slverr")
    assert p.returncode == 1 and "batch failed: status 1" in p.stderr  # XST_FAILURE
    p = _run(out, "0 0 0\n", "--fault-spec-hash")
    assert p.returncode == 1 and "accelerator init failed: status 4" in p.stderr  # XST_INVALID_VERSION
    p = _run(out, "0 0 999\n")
    assert p.returncode == 2


def test_axis_c_folder_defines_the_dma_and_cross_builds(axis_c):
    spec, model, out = axis_c
    xpar = (out / "bsp" / "xparameters.h").read_text()
    assert "#define XPAR_AXI_DMA_0_BASEADDR 0x40400000U" in xpar
    hdr = (out / "src" / "dsgen_dma.h").read_text()
    for name, off in (("MM2S_DMACR", 0x00), ("MM2S_DMASR", 0x04), ("MM2S_SA", 0x18), ("MM2S_LENGTH", 0x28),
                      ("S2MM_DMACR", 0x30), ("S2MM_DMASR", 0x34), ("S2MM_DA", 0x48), ("S2MM_LENGTH", 0x58)):  # fmt: skip
        assert f"#define DSGEN_DMA_{name}_OFFSET 0x{off:02X}U" in hdr
    lite = render_c(spec_from_model(model, SpecOptions(arch="stream")), model)
    assert "XPAR_AXI_DMA_0_BASEADDR" not in lite["bsp/xparameters.h"] and "src/dsgen_dma.c" not in lite
    require_arm_gcc()
    gcc.build_target(out)  # the DMA driver is compiled with the board's flags (-Werror)
    assert "src/dsgen_dma.c" in (out / "Makefile").read_text().split("APP_SRC :=", 1)[1].splitlines()[0]


def test_the_application_classifies_through_the_dma(axis_c, tmp_path):
    """The board application of an axis design (the same src/ on the host, over the mock DMA)
    classifies every segment with a one-vector DMA transfer, and its known-answer self-test
    goes through the DMA too (the AXI4-Stream top's control port has no FEATURE or OUTPUT
    registers): the trip log is byte-identical to ``dsgen personalize``, and stays so with the
    AXI4-Lite busy bit stuck (the classification never polls STATUS)."""
    from dsgen.verify import c_run

    from .test_c_app import steady_trips

    spec, model, out = axis_c
    app = (out / "src" / "dsgen_app.c").read_text()
    assert "Dsgen_ClassifyBatch(&app->dma, c.code, 1U, app->dma_in, app->dma_out, &res)" in app
    assert "Dsgen_Classify(" not in app and "Dsgen_DmaInitialize(&app->dma" in app
    main = (out / "target" / "main.c").read_text()
    assert "Dsgen_DmaSelfTest(&app.dma, app.dma_in, app.dma_out)" in main and "Dsgen_SelfTest(" not in main
    assert "__attribute__((aligned(32)))" in (out / "src" / "dsgen_app.h").read_text()  # the 256-bit S2MM beat
    assert "Dsgen_DmaSelfTest(&app.dma" in (out / "host" / "main.c").read_text()  # dsgen_host starts as main
    p = _run(out, "", "--selftest")  # the board main's self-test, over the mock DMA
    assert p.returncode == 0 and "self-test status 0" in p.stderr, p.stderr
    p = _run(out, "", "--selftest", "--fault-dma-stuck")
    assert p.returncode == 1 and "self-test status 31" in p.stderr  # XST_TIMEOUT
    trips = steady_trips([[(900, 1.2, 1), (2, 1.2, 0), (700, 1.6, 1)], [(1200, 0.9, 1)]])
    rep = c_run.trip_replay(out, spec, model, trips, work=tmp_path)
    assert rep["trip_segments"] >= 4 and rep["trip_mismatches"] == 0 and rep["identical"], rep["first_mismatch"]
    healthy = (tmp_path / "c_log.csv").read_bytes()
    p = c_run.run_host_app(out, tmp_path / "trips.csv", tmp_path / "stuck.csv", faults=["--fault-stuck-busy"])
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "stuck.csv").read_bytes() == healthy


def test_reference_class_of_a_known_vector(axis_c):
    """The first corner vector through the DMA equals the reference's accelerator function."""
    spec, _, out = axis_c
    p = _run(out, "0 0 0\n")
    cls, _, *ys = (int(v) for v in p.stdout.split())
    tr = reference.accelerator(spec, np.zeros((1, 3), dtype=np.int64))
    assert cls == int(tr.cls[0]) and ys == [int(v) for v in tr.y[0]]


def test_codes_across_two_words_and_an_accelerator_only_folder(tmp_path):
    """4 inputs of 9 bits: input 3's code crosses the first 32-bit word of the 64-bit beat."""
    from dsgen.quantized.build import build_spec

    from .conftest import random_cores

    require_gcc()
    rng = np.random.default_rng(3)
    spec = build_spec(
        random_cores(rng, 4, 2, 3, 5.0),
        np.zeros(4),
        np.ones(4),
        SpecOptions(arch="stream", interface="axis", input_bits=9),
    )
    emit_c(spec, None, tmp_path / "c")
    assert "#define DSGEN_AXIS_IN_BYTES 8U" in (tmp_path / "c" / "src" / "dsgen_dma.h").read_text()
    gcc.build_host(tmp_path / "c")
    vectors = make_vectors(spec, 500, seed=2)
    p = _run(tmp_path / "c", "".join(" ".join(str(int(c)) for c in row) + "\n" for row in vectors.codes))
    assert p.returncode == 0, p.stderr
    got = np.array([[int(v) for v in ln.split()] for ln in p.stdout.splitlines()])
    assert np.array_equal(got[:, 0], np.asarray(vectors.expected.cls))
    assert np.array_equal(got[:, 2:], np.asarray(vectors.expected.y))


def test_dma_batch_of_a_regressor_reports_class_1(tmp_path):
    """A FIS of 3 outputs (a regressor, no CLASS register): the batch driver's class is 1, as
    ``Classify``'s (the beat's argmax word is not a class); y and dz equal the reference's."""
    from dsgen.fis.convert import model_from_fis
    from dsgen.fis.reader import read_fis

    require_gcc()
    model = model_from_fis(read_fis(Path(__file__).resolve().parents[1] / "data" / "multi_output.fis"))
    spec = spec_from_model(model, SpecOptions(arch="stream", interface="axis"))
    assert spec.regressor and not spec.regmap.has("CLASS")
    out = tmp_path / "c"
    emit_c(spec, None, out)  # a generic model: the accelerator's C alone
    gcc.build_host(out)
    vectors = make_vectors(spec, 300, seed=5)
    p = _run(out, "".join(" ".join(str(int(c)) for c in row) + "\n" for row in vectors.codes))
    assert p.returncode == 0, p.stderr
    got = np.array([[int(v) for v in ln.split()] for ln in p.stdout.splitlines()])
    tr = vectors.expected
    assert np.all(got[:, 0] == 1) and not np.all(np.asarray(tr.cls) == 1)  # the argmax varies, the class does not
    assert np.array_equal(got[:, 2:], np.asarray(tr.y))
