"""``dsgen.json``: the machine-readable description every emitted folder carries.

It says what the folder is (``kind``: ``vhdl`` or ``c``), what it was emitted from (dsgen
version, spec hash, model SHA-256, architecture, design name, options) and which files it
holds. ``verify`` and ``dsgen synth`` read it (:func:`read_folder_info`) rather than parsing
comments or generated code; the manifest (``MANIFEST.sha256``) lists the same files with their
SHA-256 for ``sha256sum -c``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Iterable

from dsgen.errors import DsgenError
from dsgen.io_util import dumps_json
from dsgen.quantized.design import DesignSpec

#: File name of the description inside an emitted folder.
FOLDER_INFO: str = "dsgen.json"
SCHEMA: str = "dsgen-emitted-folder"
SCHEMA_VERSION: int = 1
#: The command that writes each kind of folder (for messages).
WRITERS: dict[str, str] = {"vhdl": "dsgen emit-vhdl", "c": "dsgen emit-c"}


def folder_info_text(kind: str, spec: DesignSpec, files: Iterable[str], **fields: Any) -> str:
    """The canonical JSON of a folder of *kind* emitted for *spec* holding *files* (relative
    POSIX paths; the description and the manifest are not listed), with extra *fields*."""
    from dsgen.emit.banner import banner_lines
    from dsgen.emit.manifest import MANIFEST_NAME

    doc = {
        "banner": banner_lines(spec),
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "kind": kind,
        "dsgen_version": spec.dsgen_version,
        "spec_hash": spec.spec_hash,
        "model_sha256": spec.model_sha256 or None,
        "arch": spec.arch,
        "files": sorted(f for f in files if f not in (FOLDER_INFO, MANIFEST_NAME)),
        **fields,
    }
    return dumps_json(doc)


def read_folder_info(folder: str | os.PathLike[str], kind: str) -> dict[str, Any]:
    """The description of *folder*, which must be an emitted folder of *kind*.

    Raises:
        DsgenError: the folder has no (readable) description, or is of another kind.
    """
    path = Path(folder) / FOLDER_INFO
    writer = WRITERS[kind]
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DsgenError(f"{folder}: not a folder written by `{writer}` (no {FOLDER_INFO}); emit it again") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DsgenError(f"unreadable folder description ({exc}); emit the folder again", source=str(path)) from None
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        raise DsgenError(f"not a dsgen folder description (expected schema {SCHEMA!r})", source=str(path))
    if doc.get("schema_version") != SCHEMA_VERSION:
        raise DsgenError(
            f"folder description version {doc.get('schema_version')!r}, this dsgen reads "
            f"{SCHEMA_VERSION}: emit the folder again",
            source=str(path),
        )
    if doc.get("kind") != kind:
        raise DsgenError(
            f"a {doc.get('kind')!r} folder, expected a {kind!r} folder written by `{writer}`", source=str(path)
        )
    for key in ("spec_hash", "arch", "files"):
        if key not in doc:
            raise DsgenError(f"field '{key}' missing; emit the folder again", source=str(path))
    return doc
