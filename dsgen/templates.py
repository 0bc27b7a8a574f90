"""Locating dsgen's template folder and building its jinja2 environment.

In a source or editable checkout the templates live in ``<repo>/templates``; an installed
wheel carries them as ``dsgen/templates`` (``pyproject.toml`` force-includes the folder).
"""

from __future__ import annotations

from pathlib import Path

import jinja2

_PACKAGE_DIR = Path(__file__).resolve().parent


def templates_dir() -> Path:
    """The folder holding ``vhdl/`` and ``c/`` templates (installed copy first, then the checkout)."""
    for candidate in (_PACKAGE_DIR / "templates", _PACKAGE_DIR.parent / "templates"):
        if (candidate / "vhdl").is_dir():
            return candidate
    raise FileNotFoundError(
        f"dsgen templates not found in {_PACKAGE_DIR / 'templates'} or {_PACKAGE_DIR.parent / 'templates'}"
    )


def environment(subdir: str, *, extra_dirs: tuple[Path, ...] = ()) -> jinja2.Environment:
    """A strict jinja2 environment over ``templates/<subdir>`` (plus *extra_dirs* searched after it).

    Undefined names raise, blocks keep their layout (``trim_blocks``/``lstrip_blocks``) and
    a final newline is kept, so rendering is byte-stable.
    """
    dirs = [str(templates_dir() / subdir), *(str(d) for d in extra_dirs)]
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(dirs),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )
