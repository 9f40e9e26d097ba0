"""Files replaced atomically: written to a temporary file beside the target, then renamed
over it, so a reader (or a run killed mid-write) sees the old file or the new one, never
half of one."""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path


def temporary_name(path: Path) -> Path:
    """Where ``path`` is written before its rename (a hidden file in the same folder)."""
    return path.with_name(f".{path.name}.part{path.suffix}")


@contextmanager
def replacing(path: str | Path):
    """Yield a temporary path to write; on success it replaces ``path``, on failure it is removed."""
    path = Path(path)
    partial = temporary_name(path)
    try:
        yield partial
        os.replace(partial, path)
    except OSError as err:  # e.g. a full disk: name the file the user will miss
        raise type(err)(err.errno, err.strerror, str(path)) from None
    finally:
        partial.unlink(missing_ok=True)


def write_text(path: str | Path, text: str) -> None:
    with replacing(path) as partial:
        partial.write_text(text)
