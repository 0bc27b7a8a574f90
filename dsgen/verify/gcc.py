"""Building the emitted C with gcc (host) and gcc-arm-none-eabi (board), through its Makefile.

:func:`build_host` runs ``make host`` (strict C99, ``-Wall -Wextra -Werror -pedantic``) and
:func:`build_target` runs ``make target`` (Cortex-A9, ``-mfpu=vfpv3 -mfloat-abi=hard``,
freestanding, linked with ``-nostdlib`` against the start-up code of the emitted folder), then
checks the ELF with ``arm-none-eabi-nm``: no undefined symbol and none of the hosted C
library (stdio, heap), so the board code is real bare-metal code.

Tools: ``DSGEN_CC`` / ``DSGEN_ARM_CC`` name the compilers explicitly (default ``gcc`` and
``arm-none-eabi-gcc`` on PATH); a missing tool raises :class:`~dsgen.errors.ToolError` whose
message says which Debian package provides it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from dsgen.emit.c import TARGET_ELF, TARGET_LIB
from dsgen.errors import ToolError
from dsgen.progress import ProgressFn, silent

#: Symbols of a hosted C library that bare-metal code must not pull in.
HOSTED_SYMBOLS: frozenset[str] = frozenset(
    {
        "malloc",
        "calloc",
        "realloc",
        "free",
        "printf",
        "fprintf",
        "sprintf",
        "snprintf",
        "puts",
        "putchar",
        "fopen",
        "fclose",
        "fwrite",
        "fread",
        "fgets",
        "exit",
        "abort",
        "_sbrk",
        "_write",
        "_read",
        "sqrt",
    }
)
_PACKAGES = {"gcc": "gcc", "arm-none-eabi-gcc": "gcc-arm-none-eabi", "make": "make"}
#: Seconds before a build is abandoned.
BUILD_TIMEOUT_S: float = 600.0


@dataclass(frozen=True)
class BuildResult:
    """Outcome of one ``make`` run: the command, its output, and the seconds it took."""

    target: str
    command: tuple[str, ...]
    stdout: str
    stderr: str
    seconds: float

    @property
    def warnings(self) -> int:
        """Lines of compiler output that mention a warning (0 for a clean build)."""
        return sum("warning" in ln.lower() for ln in (self.stdout + self.stderr).splitlines())


def _tool(env_var: str, default: str) -> str:
    name = os.environ.get(env_var) or default
    path = shutil.which(name)
    if path is None:
        pkg = _PACKAGES.get(os.path.basename(name), name)
        raise ToolError(
            f"{name} not found (set {env_var}, or install the Debian package '{pkg}': apt-get install {pkg})"
        )
    return path


def find_host_cc() -> str:
    """The host C compiler (``DSGEN_CC`` or ``gcc``)."""
    return _tool("DSGEN_CC", "gcc")


def find_arm_cc() -> str:
    """The bare-metal ARM compiler (``DSGEN_ARM_CC`` or ``arm-none-eabi-gcc``)."""
    return _tool("DSGEN_ARM_CC", "arm-none-eabi-gcc")


def have_arm_cc() -> bool:
    """True when :func:`find_arm_cc` would succeed."""
    try:
        find_arm_cc()
    except ToolError:
        return False
    return True


def _make(c_dir: Path, target: str, variables: dict[str, str], progress: ProgressFn) -> BuildResult:
    make = _tool("DSGEN_MAKE", "make")
    if not (c_dir / "Makefile").is_file():
        raise ToolError(f"{c_dir}: no Makefile (emit the C first with `dsgen emit-c`)")
    cmd = (make, "-C", str(c_dir), target, *(f"{k}={v}" for k, v in variables.items()))
    progress(f"gcc: make {target} in {c_dir}")
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=BUILD_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        raise ToolError(f"make {target} in {c_dir} did not finish within {BUILD_TIMEOUT_S:g} s") from None
    res = BuildResult(target, cmd, proc.stdout, proc.stderr, time.perf_counter() - t0)
    if proc.returncode != 0:
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-20:])
        raise ToolError(f"make {target} failed in {c_dir} (exit {proc.returncode}):\n{tail}")
    return res


def build_host(c_dir: str | os.PathLike[str], *, progress: ProgressFn = silent) -> BuildResult:
    """``make host``: the mock-AXI host programs (see :data:`dsgen.emit.c.HOST_PROGRAMS`)."""
    return _make(Path(c_dir), "host", {"CC": find_host_cc()}, progress)


def build_target(c_dir: str | os.PathLike[str], *, with_app: bool = True, progress: ProgressFn = silent) -> BuildResult:
    """``make target``: the bare-metal ELF, then :func:`check_bare_metal` on it; of an
    accelerator-only folder (*with_app* false) the driver library, then
    :func:`check_bare_metal_library`."""
    arm = find_arm_cc()
    folder = Path(c_dir)
    if with_app:
        res = _make(folder, "target", {"ARM_CC": arm}, progress)
        check_bare_metal(folder / TARGET_ELF, arm)
    else:
        res = _make(folder, "target", {"ARM_CC": arm, "ARM_AR": _binutil(arm, "ar")}, progress)
        check_bare_metal_library(folder / TARGET_LIB, arm)
    return res


def _binutil(arm_cc: str, tool: str) -> str:
    """The binutils *tool* (``nm``, ``ar``) beside the cross compiler *arm_cc*."""
    guess = arm_cc[: -len("gcc")] + tool if arm_cc.endswith("gcc") else f"arm-none-eabi-{tool}"
    path = shutil.which(guess) or shutil.which(f"arm-none-eabi-{tool}")
    if path is None:
        raise ToolError(f"arm-none-eabi-{tool} not found (Debian package binutils-arm-none-eabi)")
    return path


def _nm(arm_cc: str) -> str:
    return _binutil(arm_cc, "nm")


def elf_symbols(elf: str | os.PathLike[str], arm_cc: str | None = None) -> dict[str, str]:
    """``{symbol: nm type letter}`` of an ARM ELF (``U`` = undefined)."""
    nm = _nm(arm_cc or find_arm_cc())
    proc = subprocess.run([nm, str(elf)], capture_output=True, text=True, timeout=60)
    if proc.returncode != 0:
        raise ToolError(f"{nm} {elf} failed: {proc.stderr.strip()}")
    out: dict[str, str] = {}
    for line in proc.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 2:
            out[parts[-1]] = parts[-2]
    return out


def check_bare_metal(elf: Path, arm_cc: str | None = None) -> dict[str, str]:
    """Raise :class:`ToolError` unless *elf* is a linked image with ``main`` and ``_start``, no
    undefined symbol and no symbol of a hosted C library (:data:`HOSTED_SYMBOLS`)."""
    if not elf.is_file():
        raise ToolError(f"{elf}: the bare-metal image was not built")
    syms = elf_symbols(elf, arm_cc)
    undefined = sorted(s for s, t in syms.items() if t == "U")
    if undefined:
        raise ToolError(f"{elf}: undefined symbols {undefined}")
    hosted = sorted(HOSTED_SYMBOLS & set(syms))
    if hosted:
        raise ToolError(f"{elf}: pulls in hosted C library symbols {hosted} (the board code must be bare metal)")
    for need in ("main", "_start"):
        if need not in syms:
            raise ToolError(f"{elf}: no {need} symbol")
    return syms


def check_bare_metal_library(lib: Path, arm_cc: str | None = None) -> set[str]:
    """Raise :class:`ToolError` unless *lib* is an ARM archive whose members reference no
    symbol outside it (the driver needs nothing but its own objects: no C library, hosted or
    not) and define the driver's entry points; returns the symbols it defines."""
    if not lib.is_file():
        raise ToolError(f"{lib}: the bare-metal driver library was not built")
    nm = _nm(arm_cc or find_arm_cc())
    proc = subprocess.run([nm, str(lib)], capture_output=True, text=True, timeout=60)
    if proc.returncode != 0:
        raise ToolError(f"{nm} {lib} failed: {proc.stderr.strip()}")
    defined: set[str] = set()
    undefined: set[str] = set()
    for line in proc.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 2 and not line.endswith(":"):
            (undefined if parts[-2] == "U" else defined).add(parts[-1])
    missing = sorted(undefined - defined)
    if missing:
        raise ToolError(f"{lib}: references symbols outside the driver {missing} (it must link bare metal alone)")
    hosted = sorted(HOSTED_SYMBOLS & (defined | undefined))
    if hosted:
        raise ToolError(f"{lib}: pulls in hosted C library symbols {hosted}")
    return defined
