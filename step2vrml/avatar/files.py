"""Reading avatar files from disk: bytes (gunzipped when gzip, at most inputs.LIMITS.max_avatar_bytes) or a StepError naming the file."""

from __future__ import annotations

from pathlib import Path

from .. import inputs


def read_file_bytes(path: Path) -> bytes:
    """The file's bytes, gunzipped if it is a gzip file (.wrz, .x3dz or any gzip content), bounded after decompression."""
    return inputs.read_bytes(path, "avatar", inputs.LIMITS.max_avatar_bytes)
