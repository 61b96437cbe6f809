"""SHA-256 of files and example lists, to pin what a model was trained on (sidecars, reports)."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, 'rb') as stream:
        for block in iter(lambda: stream.read(1 << 20), b''):
            digest.update(block)
    return digest.hexdigest()


def examples_sha256(rows: list[Any]) -> str:
    """SHA-256 of a list of example dataclasses (their repr), to pin what a model was trained on."""
    digest = hashlib.sha256()
    for row in rows:
        digest.update(repr(row).encode('utf-8'))
        digest.update(b'\n')
    return digest.hexdigest()
