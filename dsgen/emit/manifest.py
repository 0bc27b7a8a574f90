"""The manifest of an emitted folder: every generated file with its SHA-256.

The file (``MANIFEST.sha256``) is ``sha256sum`` compatible (``sha256sum -c MANIFEST.sha256``
in the folder checks it): a ``#`` banner, then ``<sha256>  <relative path>`` lines sorted by
path. It is byte-stable: no timestamps, paths relative to the folder, POSIX separators.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Iterable, Mapping

from dsgen.emit.banner import banner
from dsgen.errors import DataError
from dsgen.io_util import atomic_write_text, sha256_bytes, sha256_file
from dsgen.quantized.design import DesignSpec

MANIFEST_NAME: str = "MANIFEST.sha256"


def manifest_text(
    spec: DesignSpec | None,
    out_dir: str | os.PathLike[str],
    files: Iterable[str | os.PathLike[str]],
    *,
    kind: str = "",
) -> str:
    """The manifest text for *files* (absolute or relative to *out_dir*), sorted by path."""
    root = Path(out_dir).resolve()
    rows: dict[str, str] = {}
    for f in files:
        p = Path(f)
        p = (p if p.is_absolute() else root / p).resolve()
        try:
            rel = p.relative_to(root).as_posix()
        except ValueError:
            raise DataError(f"{p}: not inside the emitted folder {root}") from None
        if rel == MANIFEST_NAME:
            continue
        rows[rel] = sha256_file(p)
    return _manifest(spec, rows, kind)


def manifest_of(spec: DesignSpec | None, files: Mapping[str, str], *, kind: str = "") -> str:
    """The manifest text of in-memory *files* (``{relative POSIX path: text}``, UTF-8)."""
    rows = {rel: sha256_bytes(text.encode("utf-8")) for rel, text in files.items() if rel != MANIFEST_NAME}
    return _manifest(spec, rows, kind)


def _manifest(spec: DesignSpec | None, rows: Mapping[str, str], kind: str) -> str:
    head = banner(spec, comment="#") if spec is not None else "# dsgen manifest - generated file - DO NOT EDIT\n"
    if kind:
        head += f"# kind {kind}\n"
    return head + "".join(f"{rows[r]}  {r}\n" for r in sorted(rows))


def write_manifest(
    spec: DesignSpec | None,
    out_dir: str | os.PathLike[str],
    files: Iterable[str | os.PathLike[str]],
    *,
    kind: str = "",
    name: str = MANIFEST_NAME,
) -> Path:
    """Write the manifest of *files* into ``out_dir/name`` (atomically); return its path."""
    path = Path(out_dir) / name
    atomic_write_text(path, manifest_text(spec, out_dir, files, kind=kind))
    return path


def read_manifest(path: str | os.PathLike[str]) -> dict[str, str]:
    """``{relative path: sha256}`` from a manifest file."""
    out = {}
    for n, line in enumerate(Path(path).read_text(encoding="utf-8").splitlines(), start=1):
        if not line or line.startswith("#"):
            continue
        digest, sep, rel = line.partition("  ")
        if not sep or len(digest) != 64:
            raise DataError("expected '<sha256>  <path>'", source=str(path), line=n)
        out[rel] = digest
    return out


def check_manifest(out_dir: str | os.PathLike[str], name: str = MANIFEST_NAME) -> list[str]:
    """Relative paths whose current SHA-256 differs from the manifest (or that are missing);
    ``[name]`` when the manifest itself is missing."""
    root = Path(out_dir)
    if not (root / name).is_file():
        return [name]
    bad = []
    for rel, digest in read_manifest(root / name).items():
        p = root / rel
        if not p.is_file() or sha256_file(p) != digest:
            bad.append(rel)
    return bad
