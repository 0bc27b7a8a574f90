"""C emitter (``dsgen emit-c``): the bare-metal PS application, its driver and the host mocks.

:func:`emit_c` renders ``templates/c`` with the declarations of
:func:`dsgen.emit.c_decls.c_declarations` into this layout::

    Makefile             make host (gcc, strict C99) / make target (arm-none-eabi, bare metal)
    MANIFEST.sha256      every file with its SHA-256
    dsgen.json           what the folder is and was emitted from: spec hash, model SHA-256, options, files
    src/                 the board code: driver (dsgen_hw.h, dsgen_l.h, dsgen.h/.c, dsgen_g.c,
                         dsgen_sinit.c, dsgen_selftest.c), parameters, vehicle-bus HAL header, streaming
                         features, planes, the application's main loop
    bsp/                 minimal stand-ins of the Xilinx BSP headers (xil_types.h, xil_io.h,
                         xstatus.h, xparameters.h)
    target/              board entry point, mailbox HAL binding, start-up code, linker script
    host/                mock AXI layer over the bit-exact accelerator model, mock HAL (trip
                         CSV replay + log), host main, exhaustive sweep, vector runner, benchmark

Every file opens with the banner of :mod:`dsgen.emit.banner`; the same spec, model and
options give byte-identical files.
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass
from pathlib import Path

from dsgen.emit.banner import banner
from dsgen.emit.c_decls import LOWER, PREFIX, CAppOptions, c_declarations
from dsgen.emit.folder_info import FOLDER_INFO, folder_info_text, read_folder_info
from dsgen.emit.manifest import MANIFEST_NAME, manifest_of
from dsgen.errors import DsgenError
from dsgen.io_util import atomic_folder
from dsgen.model_file import TrainedModel
from dsgen.progress import ProgressFn, silent
from dsgen.quantized.design import DesignSpec
from dsgen.templates import environment

#: Compiler flags of the generated Makefile.
WARN_FLAGS: tuple[str, ...] = ("-Wall", "-Wextra", "-Werror", "-pedantic")
HOST_FLAGS: tuple[str, ...] = ("-std=c99", "-O2", "-fno-math-errno", "-ffp-contract=off")
ARM_FLAGS: tuple[str, ...] = (
    "-std=c99",
    "-O2",
    "-mcpu=cortex-a9",
    "-mfpu=vfpv3",
    "-mfloat-abi=hard",
    "-marm",
    "-ffreestanding",
    "-fno-math-errno",
    "-ffp-contract=off",
    "-ffunction-sections",
    "-fdata-sections",
)
ARM_LD_FLAGS: tuple[str, ...] = ("-nostdlib", "-nostartfiles", "-Wl,--gc-sections")


@dataclass(frozen=True)
class CFile:
    """One generated file: its template (``None``: the register map renders it), output path
    relative to the folder, and comment style of its banner."""

    template: str | None
    path: str
    comment: str = "/*"
    app: bool = False  # part of the application (needs the model), not of the accelerator
    axis: bool = False  # only for the AXI4-Stream top (spec interface axis): the DMA driver and its mock


FILES: tuple[CFile, ...] = (
    CFile("Makefile.j2", "Makefile", "#"),
    CFile("bsp_xil_types.h.j2", "bsp/xil_types.h"),
    CFile("bsp_xil_io.h.j2", "bsp/xil_io.h"),
    CFile("bsp_xstatus.h.j2", "bsp/xstatus.h"),
    CFile("bsp_xparameters.h.j2", "bsp/xparameters.h"),
    CFile(None, f"src/{LOWER}_hw.h"),
    CFile("src_l.h.j2", f"src/{LOWER}_l.h"),
    CFile("src_drv.h.j2", f"src/{LOWER}.h"),
    CFile("src_drv.c.j2", f"src/{LOWER}.c"),
    CFile("src_drv_g.c.j2", f"src/{LOWER}_g.c"),
    CFile("src_drv_sinit.c.j2", f"src/{LOWER}_sinit.c"),
    CFile("src_drv_selftest.c.j2", f"src/{LOWER}_selftest.c"),
    CFile("src_params.h.j2", f"src/{LOWER}_params.h", app=True),
    CFile("src_params.c.j2", f"src/{LOWER}_params.c", app=True),
    CFile("src_hal.h.j2", f"src/{LOWER}_hal.h", app=True),
    CFile("src_features.h.j2", f"src/{LOWER}_features.h", app=True),
    CFile("src_features.c.j2", f"src/{LOWER}_features.c", app=True),
    CFile("src_planes.h.j2", f"src/{LOWER}_planes.h", app=True),
    CFile("src_planes.c.j2", f"src/{LOWER}_planes.c", app=True),
    CFile("src_app.h.j2", f"src/{LOWER}_app.h", app=True),
    CFile("src_app.c.j2", f"src/{LOWER}_app.c", app=True),
    CFile("target_main.c.j2", "target/main.c", app=True),
    CFile("target_hal_mailbox.c.j2", "target/hal_mailbox.c", app=True),
    CFile("target_startup.S.j2", "target/startup.S", app=True),
    CFile("target_link.ld.j2", "target/link.ld", app=True),
    CFile("host_xil_io.h.j2", "host/xil_io.h"),
    CFile("host_accel_model.h.j2", "host/accel_model.h"),
    CFile("host_accel_model.c.j2", "host/accel_model.c"),
    CFile("host_mock_axi.h.j2", "host/mock_axi.h"),
    CFile("host_mock_axi.c.j2", "host/mock_axi.c"),
    CFile("host_mock_hal.h.j2", "host/mock_hal.h", app=True),
    CFile("host_mock_hal.c.j2", "host/mock_hal.c", app=True),
    CFile("host_main.c.j2", "host/main.c", app=True),
    CFile("host_sweep.c.j2", "host/sweep.c"),
    CFile("host_vectors.c.j2", "host/vectors.c"),
    CFile("host_bench.c.j2", "host/bench.c", app=True),
)

#: The files only an AXI4-Stream design (spec interface axis) has: the DMA batch driver, the
#: mock DMA and its host program.
AXIS_FILES: tuple[CFile, ...] = (
    CFile("src_dma.h.j2", f"src/{LOWER}_dma.h", axis=True),
    CFile("src_dma.c.j2", f"src/{LOWER}_dma.c", axis=True),
    CFile("host_mock_dma.h.j2", "host/mock_dma.h", axis=True),
    CFile("host_mock_dma.c.j2", "host/mock_dma.c", axis=True),
    CFile("host_dma_vectors.c.j2", "host/dma_vectors.c", axis=True),
)

#: The AXI DMA's base address in xparameters.h for an axis design (``XPAR_AXI_DMA_0_BASEADDR``;
#: Vivado's default for ``axi_dma_0`` on M_AXI_GP0) and its register block.
DMA_BASE_ADDRESS: int = 0x40400000
#: Width of the DMA's buffer length registers (``c_sg_length_width`` of the block design).
DMA_LENGTH_BITS: int = 23
#: The DMA batch driver's host program (axis designs).
DMA_PROGRAM: str = f"{LOWER}_dma_vectors"

#: The board application's sources (driver, features, planes, main loop).
APP_SOURCES: tuple[str, ...] = tuple(
    f"src/{LOWER}{s}.c" for s in ("", "_g", "_sinit", "_selftest", "_params", "_features", "_planes", "_app")
)
#: The driver's sources (embeddedsw layout: the driver, _g.c, _sinit.c, _selftest.c).
DRIVER_SOURCES: tuple[str, ...] = APP_SOURCES[:4]
TARGET_SOURCES: tuple[str, ...] = ("target/startup.S", "target/main.c", "target/hal_mailbox.c")
MOCK_SOURCES: tuple[str, ...] = ("host/mock_axi.c", "host/accel_model.c")

#: Host programs of the accelerator (always emitted): name -> sources.
ACCEL_PROGRAMS: dict[str, tuple[str, ...]] = {
    f"{LOWER}_vectors": DRIVER_SOURCES + MOCK_SOURCES + ("host/vectors.c",),
    f"{LOWER}_sweep": ("host/accel_model.c", "host/sweep.c"),
}
#: Host programs of the application (emitted with a model).
APP_PROGRAMS: dict[str, tuple[str, ...]] = {
    f"{LOWER}_host": APP_SOURCES + MOCK_SOURCES + ("host/mock_hal.c", "host/main.c"),
    f"{LOWER}_bench": DRIVER_SOURCES
    + (f"src/{LOWER}_params.c", f"src/{LOWER}_features.c")
    + MOCK_SOURCES
    + ("host/bench.c",),
}
HOST_PROGRAMS: dict[str, tuple[str, ...]] = {**ACCEL_PROGRAMS, **APP_PROGRAMS}
#: The bare-metal image, relative to the folder, after ``make target``.
TARGET_ELF: str = f"build/target/{LOWER}_app.elf"
#: ``make target`` of an accelerator-only folder (no model, no application): the driver as a
#: bare-metal static library.
TARGET_LIB: str = f"build/target/lib{LOWER}.a"
#: The folder's description (:mod:`dsgen.emit.folder_info`): spec hash, model, options, files.
EMIT_INFO: str = FOLDER_INFO


def host_program(c_dir: str | os.PathLike[str], name: str) -> Path:
    """Path of host program *name* (a key of :data:`HOST_PROGRAMS`) after ``make host``."""
    if name not in HOST_PROGRAMS and name != DMA_PROGRAM:
        raise KeyError(f"no host program {name!r}; expected one of {sorted(HOST_PROGRAMS)} or {DMA_PROGRAM}")
    return Path(c_dir) / "build" / "host" / name


def axis_decls(spec: DesignSpec) -> dict[str, object]:
    """What the DMA driver's templates read: the beats of the AXI4-Stream top
    (:func:`dsgen.emit.vhdl.axis_layout`) in bytes and words, the DMA's address and length limit."""
    from dsgen.emit.vhdl import axis_layout

    lay = axis_layout(spec)
    return {
        "in_bytes": lay["s_bits"] // 8,
        "in_words": lay["s_bits"] // 32,
        "out_bytes": lay["m_bits"] // 8,
        "out_words": lay["m_bits"] // 32,
        "dma_address": f"0x{DMA_BASE_ADDRESS:08X}U",
        "length_bits": DMA_LENGTH_BITS,
        "max_bytes": (1 << DMA_LENGTH_BITS) - 1,
    }


def host_programs(spec: DesignSpec, with_app: bool) -> dict[str, tuple[str, ...]]:
    """The host programs of *spec*'s folder: :data:`HOST_PROGRAMS` (or :data:`ACCEL_PROGRAMS`
    without a model); for an axis design every one linking the mock AXI layer also links the
    mock DMA, and :data:`DMA_PROGRAM` runs the DMA batch driver."""
    programs = dict(HOST_PROGRAMS if with_app else ACCEL_PROGRAMS)
    if spec.interface != "axis":
        return programs
    out = {
        k: v
        + ((f"src/{LOWER}_dma.c",) if f"src/{LOWER}_app.c" in v else ())  # the application classifies through the DMA
        + (("host/mock_dma.c",) if "host/mock_axi.c" in v else ())
        for k, v in programs.items()
    }
    out[DMA_PROGRAM] = (
        DRIVER_SOURCES + (f"src/{LOWER}_dma.c",) + MOCK_SOURCES + ("host/mock_dma.c", "host/dma_vectors.c")
    )
    return out


def render_c(spec: DesignSpec, model: TrainedModel | None, options: CAppOptions = CAppOptions()) -> dict[str, str]:
    """``{relative path: text}`` of every generated file (without the manifest).

    With *model* ``None``: only the accelerator part (driver, BSP stand-ins, mock AXI layer,
    bit-exact model, sweep and vector programs), for specs of any shape.
    """
    decls = c_declarations(spec, model, options)
    decls["flags"] = {"warn": WARN_FLAGS, "host": HOST_FLAGS, "arm": ARM_FLAGS, "arm_ld": ARM_LD_FLAGS}
    axis = spec.interface == "axis"
    decls["files"] = {
        "app": APP_SOURCES + ((f"src/{LOWER}_dma.c",) if axis else ()),
        "target": TARGET_SOURCES,
        "driver": DRIVER_SOURCES + ((f"src/{LOWER}_dma.c",) if axis else ()),
        "host_common": MOCK_SOURCES + (("host/mock_dma.c",) if axis else ()),
    }
    decls["programs"] = [{"name": k, "sources": v} for k, v in host_programs(spec, model is not None).items()]
    decls["axis"] = axis_decls(spec) if axis else None
    env = environment("c")
    out: dict[str, str] = {}
    for f in FILES + AXIS_FILES:
        if (f.app and model is None) or (f.axis and not axis):
            continue
        text_banner = banner(spec, f.comment).rstrip("\n")
        if f.template is None:
            out[f.path] = spec.regmap.render_c_header(PREFIX, guard=f"{PREFIX}_HW_H", banner=text_banner + "\n")
            continue
        ctx = dict(decls, banner=text_banner, banner_make=text_banner, banner_asm=text_banner)
        out[f.path] = env.get_template(f.template).render(**ctx)
    # regmap.json and dsgen.svd (what a debugger of the PS software loads) at the board's base address
    from dsgen.emit.regdesc import register_descriptions

    out.update(register_descriptions(spec, LOWER, base_address=options.board.base_address))
    return out


def emitted_files(spec: DesignSpec, model: TrainedModel | None, options: CAppOptions = CAppOptions()) -> dict[str, str]:
    """Every file :func:`emit_c` writes: :func:`render_c`, then :data:`EMIT_INFO` and the manifest."""
    files = render_c(spec, model, options)
    files[EMIT_INFO] = folder_info_text(
        "c",
        spec,
        files,
        model_sha256=model.file_sha256 if model else None,
        with_app=model is not None,
        options=asdict(options),
    )
    files[MANIFEST_NAME] = manifest_of(spec, files, kind="c")
    return files


def emit_c(
    spec: DesignSpec,
    model: TrainedModel | None,
    out_dir: str | os.PathLike[str],
    *,
    options: CAppOptions = CAppOptions(),
    progress: ProgressFn = silent,
    force: bool = False,
) -> list[Path]:
    """Write the C application for *spec* and *model* into *out_dir*; return the written paths.

    *model* ``None`` writes only the accelerator part (see :func:`render_c`). The folder is
    written whole or not at all and replaces an earlier emission whole (its ``build/`` too);
    a foreign non-empty folder is refused unless *force* (:func:`dsgen.io_util.atomic_folder`).

    Raises:
        SpecError: the spec does not fit the 64-bit C model.
        DsgenError: the model does not belong to the spec, or an option is invalid.
    """
    root = Path(out_dir).resolve()
    files = emitted_files(spec, model, options)
    with atomic_folder(root, marker=MANIFEST_NAME, force=force) as tmp:
        for rel, text in files.items():
            p = tmp / rel
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text(text, encoding="utf-8", newline="\n")
    paths = [root / rel for rel in files]
    progress(f"emit-c: wrote {len(paths)} files to {root}")
    return paths


def options_from_info(info: dict) -> CAppOptions:
    """The :class:`CAppOptions` recorded in an emitted folder's :data:`EMIT_INFO`."""
    from dsgen.emit.c_decls import BoardOptions

    try:
        opts = dict(info["options"])
        opts["board"] = BoardOptions(**opts["board"])
        return CAppOptions(**opts)
    except (KeyError, TypeError, ValueError) as exc:
        raise DsgenError(f"{EMIT_INFO}: unreadable options ({exc}); emit the folder again") from None


def read_emit_info(c_dir: str | os.PathLike[str]) -> dict:
    """What the folder *c_dir* was emitted from (``spec_hash``, ``model_sha256``, ``with_app``,
    ``options``, ``files``); :class:`DsgenError` if it is not a folder written by :func:`emit_c`."""
    return read_folder_info(c_dir, "c")
