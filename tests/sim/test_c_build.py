"""emit-c and the gcc builds: byte-stable emission with banners and manifest, a warning-free
strict C99 host build, and the bare-metal Cortex-A9 cross build (linked ELF, no hosted libc).

Also the shared set-up of the C tests (:func:`default_setup`): the default model trained by
the pipeline on the embedded default trips, its spec, the emitted C and its host build, made
once per test process.
"""

from __future__ import annotations

import atexit
import functools
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pytest
from click.testing import CliRunner

from dsgen.data.schema import Trips
from dsgen.emit.banner import banner, banner_lines
from dsgen.emit.c import FILES, HOST_PROGRAMS, TARGET_ELF, emit_c, host_program, render_c
from dsgen.emit.c_decls import check_spec_for_c
from dsgen.emit.manifest import check_manifest
from dsgen.errors import SpecError, ToolError
from dsgen.model_file import TrainedModel, save_model
from dsgen.quantized.design import DesignSpec
from dsgen.verify import gcc

pytestmark = pytest.mark.gcc


def _require(find) -> str:
    try:
        return find()
    except ToolError as exc:
        if os.environ.get("CI"):
            pytest.fail(f"required in CI: {exc}")
        pytest.skip(f"*** C TOOLCHAIN MISSING: C tests NOT RUN *** ({exc})")


def require_gcc() -> str:
    """The host gcc (skip loudly without it locally, fail in CI)."""
    return _require(gcc.find_host_cc)


def require_arm_gcc() -> str:
    """arm-none-eabi-gcc (skip loudly without it locally, fail in CI)."""
    return _require(gcc.find_arm_cc)


@dataclass(frozen=True, eq=False)
class Setup:
    root: Path
    model_path: Path
    model: TrainedModel
    spec: DesignSpec
    trips: Trips
    c_dir: Path


def _tmpdir(prefix: str) -> Path:
    d = Path(tempfile.mkdtemp(prefix=prefix))
    atexit.register(shutil.rmtree, d, True)
    return d


@functools.lru_cache(maxsize=None)
def default_setup() -> Setup:
    """The default model (pipeline on the embedded default trips), emitted and host-built once."""
    require_gcc()
    from dsgen.pipeline import default_trips, train
    from dsgen.quantized.build import spec_from_model

    root = _tmpdir("dsgen_c_test_")
    loaded = default_trips()
    result = train(loaded)
    model = save_model(result.document, root / "model.json")
    spec = spec_from_model(model)
    emit_c(spec, model, root / "c")
    gcc.build_host(root / "c")
    return Setup(root, root / "model.json", model, spec, loaded.trips, root / "c")


@pytest.fixture(scope="module")
def setup() -> Setup:
    return default_setup()


def test_emission_is_byte_stable_with_banner_and_manifest(setup: Setup, tmp_path: Path) -> None:
    again = tmp_path / "again"
    emit_c(setup.spec, setup.model, again)
    files = sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    # + the register descriptions (regmap.json, dsgen.svd), dsgen.json, MANIFEST.sha256
    assert len(files) == len(FILES) + 4
    for rel in files:
        assert (again / rel).read_bytes() == (setup.c_dir / rel).read_bytes(), rel
        text = (again / rel).read_text()
        head = "\n".join(text.splitlines()[:8])
        assert setup.spec.spec_hash in head and "DO NOT EDIT" in head, rel
    assert check_manifest(again) == []
    (again / "src" / "dsgen_app.c").write_text("tampered\n")
    assert check_manifest(again) == ["src/dsgen_app.c"]
    lines = banner_lines(setup.spec)
    assert lines[0] in (again / "Makefile").read_text().splitlines()[0]


def test_every_number_comes_from_the_spec_and_model(setup: Setup) -> None:
    texts = render_c(setup.spec, setup.model)
    hw = texts["src/dsgen_hw.h"]
    assert f"0x{setup.spec.spec_hash32:08X}u" in hw
    assert hw == setup.spec.regmap.render_c_header("DSGEN", guard="DSGEN_HW_H", banner=banner(setup.spec, "/*"))
    params = texts["src/dsgen_params.c"]
    for v in list(setup.spec.norm_lo) + list(setup.spec.norm_hi):
        assert repr(float(v)) in params
    for pl in setup.model.planes:
        for v in pl["coefficients"]:
            assert repr(float(v)) in params
    model_c = texts["host/accel_model.c"]
    assert ", ".join(f"{int(v)}U" for v in setup.spec.mf_rom_array()[0, 0, :, 17]) in model_c
    assert f"{int(setup.spec.c_rom[2][5])}LL" in model_c


def test_host_build_is_warning_free(setup: Setup) -> None:
    res = gcc.build_host(setup.c_dir)  # up to date: make checks, nothing to rebuild
    assert res.warnings == 0
    for name in HOST_PROGRAMS:
        assert host_program(setup.c_dir, name).is_file()
    # a fresh build of one program prints no diagnostics at all
    out = subprocess.run(
        ["make", "-C", str(setup.c_dir), "-B", "build/host/dsgen_host"], capture_output=True, text=True, check=True
    )
    assert "warning" not in (out.stdout + out.stderr).lower()
    assert "-std=c99" in out.stdout and "-Werror" in out.stdout and "-pedantic" in out.stdout


def test_board_cross_build_is_bare_metal(setup: Setup) -> None:
    arm = require_arm_gcc()
    res = gcc.build_target(setup.c_dir)
    assert res.warnings == 0
    elf = setup.c_dir / TARGET_ELF
    syms = gcc.check_bare_metal(elf, arm)
    assert {"Dsgen_Initialize", "Dsgen_LookupConfig", "Dsgen_Classify", "dsgen_app_run", "_vector_table"} <= set(syms)
    readelf = shutil.which(arm[: -len("gcc")] + "readelf") or "arm-none-eabi-readelf"
    attrs = subprocess.run([readelf, "-A", "-h", str(elf)], capture_output=True, text=True, check=True).stdout
    for attr in (
        "Machine:                           ARM",
        "Tag_CPU_arch_profile: Application",
        "Tag_FP_arch: VFPv3",
        "Tag_ABI_VFP_args: VFP registers",
    ):  # hard-float Cortex-A9 code
        assert attr in attrs, attr
    # the board sources do not include a hosted header
    for rel in ("src", "target", "bsp"):
        for p in (setup.c_dir / rel).glob("*.[ch]"):
            text = p.read_text()
            for hdr in ("<stdio.h>", "<stdlib.h>", "<string.h>", "<math.h>", "malloc("):
                assert hdr not in text, (p, hdr)


def test_spec_too_wide_for_the_c_model_is_refused(setup: Setup) -> None:
    import dataclasses

    from dsgen.quantized.fixed import FixFormat

    wide = dataclasses.replace(setup.spec, spec_hash="", d_fmt=FixFormat(0, 40, 24))
    with pytest.raises(SpecError, match="D needs 64 bits"):
        check_spec_for_c(wide)


def test_emit_c_command(setup: Setup, tmp_path: Path) -> None:
    from dsgen.commands.sw import emit_c_cmd

    out = tmp_path / "cli"
    res = CliRunner().invoke(
        emit_c_cmd,
        [str(setup.model_path), "--out", str(out), "--learning-segments", "2", "--base-address", "0x40000000"],
    )
    assert res.exit_code == 0, res.output
    assert "#define XPAR_DSGEN_0_S_AXI_BASEADDR 0x40000000U" in (out / "bsp" / "xparameters.h").read_text()
    assert "#define DSGEN_LEARNING_SEGMENTS 2U" in (out / "src" / "dsgen_params.h").read_text()
    bad = CliRunner().invoke(emit_c_cmd, [str(tmp_path / "missing.json"), "--out", str(out)])
    assert bad.exit_code != 0 and "no such model file" in str(bad.exception) + bad.output
