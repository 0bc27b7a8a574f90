"""The driver's embeddedsw self-test (``Dsgen_SelfTest``, ``src/dsgen_selftest.c``): its known
answer is the bit-accurate reference's, it passes on the healthy mock, fails with the documented
status under each fault, and fails when its known answer or one of its checks is edited; the
board application runs it at start-up; every public driver function has its doxygen comment."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from dsgen import reference
from dsgen.emit.c import DRIVER_SOURCES, TARGET_ELF, emit_c, host_program, render_c
from dsgen.emit.c_decls import XSTATUS, selftest_decls
from dsgen.fidelity import trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.verify import gcc
from dsgen.verify.c_run import fault_checks

from .test_c_build import Setup, default_setup, require_arm_gcc, require_gcc

pytestmark = pytest.mark.gcc

#: Mock faults (injected after the initialization with --selftest) and the self-test's answer.
FAULTS: list[tuple[list[str], str]] = [
    (["--fault-id"], "XST_DEVICE_NOT_FOUND"),
    (["--fault-config"], "XST_INVALID_VERSION"),
    (["--fault-spec-hash"], "XST_INVALID_VERSION"),
    (["--fault-dz", "1"], "XST_FAILURE"),
    (["--fault-stuck-busy"], "XST_TIMEOUT"),
]
CODES = np.array([[0, 0], [5, 200], [255, 255]])


@pytest.fixture(scope="module")
def setup() -> Setup:
    return default_setup()


@pytest.fixture(scope="module")
def accel_c(tmp_path_factory) -> tuple[Path, object]:
    """An accelerator-only C folder of a small spec (2 inputs x 3 MFs, 2 cores), host-built once."""
    require_gcc()
    cores = trained_like_cores(n_inputs=2, n_mfs=3, n_cores=2, seed=4)
    spec = build_spec(cores, np.zeros(2), np.ones(2))
    d = tmp_path_factory.mktemp("selftest") / "c"
    emit_c(spec, None, d)
    gcc.build_host(d)
    return d, spec


@pytest.fixture(params=["default_model", "accel_only"])
def folder(request, setup: Setup, accel_c) -> tuple[Path, object]:
    return (setup.c_dir, setup.spec) if request.param == "default_model" else accel_c


def selftest(c_dir: Path, *flags: str):
    import subprocess

    return subprocess.run(
        [str(host_program(c_dir, "dsgen_vectors")), "--selftest", *flags],
        input="",
        capture_output=True,
        text=True,
        timeout=60,
    )


def _literals(text: str, name: str) -> list[int]:
    m = re.search(rf"{name}\[[A-Z_]+\] = \{{(.*?)\}};", text, re.S)
    assert m, name
    return [int(v) for v in re.findall(r"-?\d+", m.group(1).replace("(-2147483647 - 1)", str(-(2**31))))]


def test_known_answer_is_the_reference_answer(folder) -> None:
    c_dir, spec = folder
    text = (c_dir / "src" / "dsgen_selftest.c").read_text()
    codes = _literals(text, "SelfTestCodes")
    outputs = _literals(text, "SelfTestOutput")
    tr = reference.accelerator(spec, np.array([codes]))
    assert outputs == [int(v) for v in tr.y[0]]
    assert f"#define DSGEN_SELFTEST_CLASS {int(tr.cls[0])}U" in text
    assert f"#define DSGEN_SELFTEST_DZ_MASK 0x{int(sum(int(b) << k for k, b in enumerate(tr.dz[0]))):X}U" in text
    # the vector exercises the datapath, and a forced D = 0 on core 0 changes the answer
    assert codes != [0] * spec.n_inputs and all(0 <= c <= spec.code_max for c in codes)
    assert outputs[0] != 0 and not tr.dz[0].any()
    assert selftest_decls(spec)["codes"] == [f"{c}U" for c in codes]


def test_selftest_passes_on_the_healthy_mock(folder) -> None:
    c_dir, _ = folder
    p = selftest(c_dir)
    assert p.returncode == 0 and p.stderr == "" and p.stdout == ""


@pytest.mark.parametrize("flags, status", FAULTS, ids=[f[0][0][2:] for f in FAULTS])
def test_selftest_fails_with_the_documented_status(folder, flags: list[str], status: str) -> None:
    c_dir, _ = folder
    p = selftest(c_dir, *flags)
    assert p.returncode == 1, p.stderr
    assert f"self-test failed: status {XSTATUS[status]}\n" in p.stderr
    assert "init failed" not in p.stderr  # the fault reached the self-test, not the initialization


def test_fault_checks_report_the_selftest(accel_c) -> None:
    d, spec = accel_c
    assert fault_checks(d, spec, CODES)["selftest"] is True


def _edited(accel_c, tmp_path: Path, old: str, new: str) -> tuple[Path, object]:
    src, spec = accel_c
    d = tmp_path / "c"
    shutil.copytree(src, d, ignore=shutil.ignore_patterns("build"))
    path = d / "src" / "dsgen_selftest.c"
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    gcc.build_host(d)
    return d, spec


def test_an_edited_known_answer_fails_on_the_healthy_mock(accel_c, tmp_path: Path) -> None:
    text = (accel_c[0] / "src" / "dsgen_selftest.c").read_text()
    y0 = _literals(text, "SelfTestOutput")[0]
    old = f"SelfTestOutput[DSGEN_N_CORES] = {{\n    {y0},"
    d, spec = _edited(accel_c, tmp_path, old, old.replace(str(y0), str(y0 + 1)))
    p = selftest(d)
    assert p.returncode == 1 and f"self-test failed: status {XSTATUS['XST_FAILURE']}\n" in p.stderr
    got = fault_checks(d, spec, CODES)
    assert got["selftest"] is False and all(v for k, v in got.items() if k != "selftest"), got


@pytest.mark.parametrize(
    "old, new",
    [
        ("if (Value != DSGEN_ID_VALUE)", "if (0 && Value != DSGEN_ID_VALUE)"),
        ("if (Value != DSGEN_SPEC_HASH_VALUE)", "if (0 && Value != DSGEN_SPEC_HASH_VALUE)"),
        ("    return Status;\n}", "    return XST_SUCCESS;\n}"),
    ],
    ids=["id", "spec_hash", "known_answer"],
)
def test_a_disabled_selftest_check_is_caught(accel_c, tmp_path: Path, old: str, new: str) -> None:
    d, spec = _edited(accel_c, tmp_path, old, new)
    got = fault_checks(d, spec, CODES)
    assert got["selftest"] is False and all(v for k, v in got.items() if k != "selftest"), got


def test_selftest_is_a_driver_source(setup: Setup) -> None:
    assert "src/dsgen_selftest.c" in DRIVER_SOURCES
    make = (setup.c_dir / "Makefile").read_text()
    for prog in ("dsgen_vectors", "dsgen_host", "dsgen_bench"):
        rule = next(ln for ln in make.splitlines() if ln.startswith(f"$(HOST_BIN)/{prog}:"))
        assert "src/dsgen_selftest.c" in rule, prog
    app_src = next(ln for ln in make.splitlines() if ln.startswith("APP_SRC :="))
    assert "src/dsgen_selftest.c" in app_src


def test_board_start_up_runs_the_selftest(setup: Setup) -> None:
    main = render_c(setup.spec, setup.model)["target/main.c"]
    init = main.index("dsgen_app_init(&app")
    st = main.index("status = Dsgen_SelfTest(&app.accel);")
    run = main.index("return dsgen_app_run(&app);")
    assert init < st < run
    assert "dsgen_hal_fatal(status);" in main[st:run]
    arm = require_arm_gcc()
    gcc.build_target(setup.c_dir)
    assert "Dsgen_SelfTest" in gcc.check_bare_metal(setup.c_dir / TARGET_ELF, arm)


def test_every_public_driver_function_has_a_doxygen_comment(setup: Setup) -> None:
    header = render_c(setup.spec, setup.model)["src/dsgen.h"]
    names = [
        "LookupConfig",
        "CfgInitialize",
        "Initialize",
        "SoftReset",
        "IsBusy",
        "IsDone",
        "Start",
        "WaitDone",
        "ReadResult",
        "Classify",
        "SelfTest",
    ]
    protos = re.findall(r"/\*\*((?:(?!\*/).)*)\*/\n([^\n;]*\bDsgen_(\w+)\(([^)]*)\));", header, re.S)
    documented = {name: (doc, params) for doc, _, name, params in protos}
    assert sorted(documented) == sorted(names)
    for name, (doc, params) in documented.items():
        assert "@brief" in doc, name
        for p in re.findall(r"(\w+)(?:\[[^\]]*\])?\s*(?:,|$)", params):
            assert f"@param {p}" in doc, (name, p)
        returns_value = not re.search(rf"\bvoid Dsgen_{name}\(", header)
        assert ("@return" in doc) == returns_value, name
    # every function the header declares is one of them
    assert set(re.findall(r"^(?![ /]\*)[^\n]*\bDsgen_(\w+)\([^\n]*\);$", header, re.M)) == set(names)
