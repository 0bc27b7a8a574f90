"""Running GHDL as a subprocess: find a backend, analyse, elaborate, simulate (synthesis with
``ghdl --synth`` is :mod:`dsgen.hwsynth.ghdl_synth`).

Debian ships one binary per code generator (``ghdl-mcode``, ``ghdl-llvm``, ``ghdl-gcc``)
and a ``/usr/bin/ghdl`` shell wrapper that picks ``ghdl-$GHDL_BACKEND`` or falls back to
mcode, then gcc, then llvm. :func:`find_ghdl` prefers the llvm binary (compiled simulation,
about twice as fast as mcode for our testbenches), then the wrapper/any ``ghdl`` on PATH;
``DSGEN_GHDL`` names a binary explicitly. The backend is read from ``ghdl --version``
("llvm code generator", "mcode code generator", "GCC back-end code generator").

With llvm and gcc, elaboration links an executable that is then run; with mcode,
``ghdl -r`` elaborates and runs in memory. :func:`simulate` hides the difference.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Mapping, Sequence

from dsgen.errors import ToolError
from dsgen.progress import ProgressFn, silent

#: Binaries tried, in order of preference, when ``DSGEN_GHDL`` is not set.
GHDL_CANDIDATES: tuple[str, ...] = ("ghdl-llvm", "ghdl-gcc", "ghdl", "ghdl-mcode")
STD_FLAG: str = "--std=08"


@dataclass(frozen=True)
class Ghdl:
    """A GHDL installation: the binary to call and its code generator."""

    exe: str
    backend: str  # "llvm", "gcc" or "mcode"
    version: str

    @property
    def compiles(self) -> bool:
        """True when elaboration links an executable (llvm, gcc)."""
        return self.backend in ("llvm", "gcc")


@dataclass(frozen=True)
class SimResult:
    """Output of one simulation run."""

    stdout: str
    stderr: str
    returncode: int
    seconds: float
    commands: tuple[tuple[str, ...], ...] = field(default=())


def _backend_of(version_text: str) -> str | None:
    text = version_text.lower()
    if "llvm code generator" in text:
        return "llvm"
    if "mcode code generator" in text:
        return "mcode"
    if "gcc" in text and "code generator" in text:
        return "gcc"
    return None


def find_ghdl() -> Ghdl:
    """The GHDL to use (see the module doc). Raises :class:`ToolError` when none works."""
    explicit = os.environ.get("DSGEN_GHDL")
    candidates = [explicit] if explicit else list(GHDL_CANDIDATES)
    tried: list[str] = []
    for name in candidates:
        path = shutil.which(name) if name else None
        if not path:
            tried.append(f"{name}: not found")
            continue
        try:
            out = subprocess.run([path, "--version"], capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.TimeoutExpired) as exc:
            tried.append(f"{name}: {exc}")
            continue
        backend = _backend_of(out.stdout + out.stderr)
        if out.returncode != 0 or backend is None:
            tried.append(f"{name}: 'ghdl --version' failed or named no code generator")
            continue
        first = (out.stdout.splitlines() or [""])[0].strip()
        return Ghdl(exe=path, backend=backend, version=first)
    raise ToolError("GHDL not usable (install the Debian packages ghdl and ghdl-llvm): " + "; ".join(tried))


def _run(cmd: Sequence[str], cwd: Path, what: str, timeout: float | None) -> subprocess.CompletedProcess:
    try:
        proc = subprocess.run(list(cmd), cwd=cwd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        raise ToolError(f"GHDL {what} timed out after {timeout:.0f} s: {' '.join(cmd)}") from exc
    except OSError as exc:
        raise ToolError(f"GHDL {what} could not start: {exc}") from exc
    return proc


_DIAG = re.compile(r":\d+:\d+:")


def _first_error(text: str, limit: int = 3) -> str:
    """The first few error lines of GHDL's output (file:line:col: message), else its last line."""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    diags = [ln for ln in lines if _DIAG.search(ln) and "warning" not in ln.lower()]
    diags = [ln for ln in diags if "(assertion warning)" not in ln and "(report note)" not in ln]
    if diags:
        return " | ".join(diags[:limit])
    for ln in lines:
        if "error" in ln.lower() or "failure" in ln.lower():
            return ln
    return lines[-1] if lines else "(no output)"


def analyse(ghdl: Ghdl, sources: Sequence[Path], work_dir: Path, *, timeout: float | None = 300) -> None:
    """``ghdl -a --std=08`` every source, in order, into *work_dir*."""
    work_dir.mkdir(parents=True, exist_ok=True)
    for stale in work_dir.glob("work-obj*.cf"):  # a fresh library: no unit from an older run
        stale.unlink()
    cmd = [ghdl.exe, "-a", STD_FLAG, f"--workdir={work_dir}", *[str(Path(s).resolve()) for s in sources]]
    proc = _run(cmd, work_dir, "analysis", timeout)
    if proc.returncode != 0:
        raise ToolError(f"GHDL analysis failed: {_first_error(proc.stderr + proc.stdout)}")


def elaborate(ghdl: Ghdl, top: str, work_dir: Path, *, timeout: float | None = 300) -> None:
    """``ghdl -e`` *top* (links ``work_dir/<top>`` with llvm/gcc; a check with mcode)."""
    cmd = [ghdl.exe, "-e", STD_FLAG, f"--workdir={work_dir}"]
    if ghdl.compiles:
        cmd += ["-o", str(work_dir / top)]
    cmd.append(top)
    proc = _run(cmd, work_dir, "elaboration", timeout)
    if proc.returncode != 0:
        raise ToolError(f"GHDL elaboration of {top} failed: {_first_error(proc.stderr + proc.stdout)}")


def run_command(
    ghdl: Ghdl,
    top: str,
    work_dir: Path,
    *,
    generics: Mapping[str, str | int | Path] | None = None,
    wave: Path | None = None,
) -> list[str]:
    """The command line that runs the elaborated *top* (see :func:`elaborate`).

    *generics* override top-level generics at run time (``-gNAME=VALUE``; scalars and
    strings). *wave* dumps a waveform: ``.vcd`` as VCD, anything else as GHW.
    """
    work_dir = Path(work_dir).resolve()
    run_opts = [f"-g{k}={v}" for k, v in (generics or {}).items()]
    if wave is not None:
        wave = Path(wave).resolve()
        run_opts.append(f"--vcd={wave}" if wave.suffix == ".vcd" else f"--wave={wave}")
    if ghdl.compiles:
        return [str(work_dir / top), *run_opts]
    return [ghdl.exe, "-r", STD_FLAG, f"--workdir={work_dir}", top, *run_opts]


def start_run(
    ghdl: Ghdl,
    top: str,
    work_dir: Path,
    *,
    generics: Mapping[str, str | int | Path] | None = None,
    wave: Path | None = None,
    run_dir: Path | None = None,
    log: Path | None = None,
) -> subprocess.Popen:
    """Start the elaborated *top* in the background (stdout and stderr to *log*)."""
    cmd = run_command(ghdl, top, work_dir, generics=generics, wave=wave)
    out: IO[str] | int = open(log, "w", encoding="utf-8") if log is not None else subprocess.DEVNULL  # noqa: SIM115
    try:
        return subprocess.Popen(cmd, cwd=Path(run_dir or work_dir), stdout=out, stderr=subprocess.STDOUT, text=True)
    except OSError as exc:
        raise ToolError(f"GHDL simulation could not start: {exc}") from None
    finally:
        if not isinstance(out, int):
            out.close()


def simulate(
    ghdl: Ghdl,
    sources: Sequence[Path],
    top: str,
    work_dir: Path,
    *,
    generics: Mapping[str, str | int | Path] | None = None,
    wave: Path | None = None,
    run_dir: Path | None = None,
    timeout: float | None = 900,
    progress: ProgressFn | None = None,
) -> SimResult:
    """Analyse *sources*, elaborate *top* and run it; return its output.

    The simulation runs in *run_dir* (default *work_dir*), so relative file names resolve
    there. A non-zero exit (a failed assertion of severity failure) is returned, not raised:
    the caller decides what it means.
    """
    progress = progress or silent
    work_dir = Path(work_dir).resolve()
    progress(f"ghdl ({ghdl.backend}): analysing {len(sources)} files")
    analyse(ghdl, sources, work_dir)
    progress(f"ghdl ({ghdl.backend}): elaborating {top}")
    elaborate(ghdl, top, work_dir)
    cmd = run_command(ghdl, top, work_dir, generics=generics, wave=wave)
    progress(f"ghdl ({ghdl.backend}): running {top}")
    t1 = time.monotonic()
    proc = _run(cmd, Path(run_dir or work_dir), "simulation", timeout)
    return SimResult(
        stdout=proc.stdout,
        stderr=proc.stderr,
        returncode=proc.returncode,
        seconds=time.monotonic() - t1,
        commands=(tuple(cmd),),
    )
