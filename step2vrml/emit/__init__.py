"""Emit stage: an avatar scene, its humanoid and evaluated clips in; the text of one output file out.

`emit(fmt, scene, humanoid, animations, options, warnings)` dispatches on the
format name (`wrl`, `x3d`, `x3dv`, `html`, `json`, `glb`, `gltf`, `bvh`);
`format_for_path` picks the format from an output file's extension. Each
format is one module with `emit(...)` and its `SUFFIX` (`module:function`
when one module writes two formats: glTF's binary and JSON forms). Binary
formats return bytes, the others text.
"""

from __future__ import annotations

import importlib
import re
from pathlib import Path

from ..diagnostics import Diagnostic, did_you_mean, fail
from .common import EmitOptions

FORMATS: dict[str, str] = {"wrl": "vrml97", "x3d": "x3d", "x3dv": "x3dv", "html": "x3dom",
                           "json": "json", "glb": "gltf", "gltf": "gltf:emit_json", "bvh": "bvh"}
EXTENSIONS: dict[str, str] = {".wrl": "wrl", ".x3d": "x3d", ".x3dv": "x3dv", ".html": "html",
                              ".htm": "html", ".json": "json", ".glb": "glb", ".gltf": "gltf",
                              ".bvh": "bvh"}
BINARY_FORMATS = frozenset({"glb"})


def emitter(fmt: str):
    """The function that writes `fmt`: emit(scene, humanoid, animations, options, warnings)."""
    where = FORMATS.get(fmt)
    if where is None:
        raise fail(f"unknown output format '{fmt}'{did_you_mean(fmt, FORMATS)}",
                   hint="formats: " + ", ".join(FORMATS))
    module, _, function = where.partition(":")
    return getattr(importlib.import_module(f".{module}", __name__), function or "emit")


def emit(fmt: str, scene, humanoid, animations, options: EmitOptions = EmitOptions(),
         warnings: list[Diagnostic] | None = None) -> str | bytes:
    """The output file in format `fmt` (bytes for BINARY_FORMATS); conversion losses go to `warnings`."""
    return emitter(fmt)(scene, humanoid, animations, options, warnings)


def format_for_path(path: str | Path | None, default: str = "wrl") -> str:
    """The format an output path's extension names (`.wrl` -> wrl); `default` for stdout (None or '-').

    EXTENSIONS is the one table that decides: an extension it lacks is a
    StepError naming the known ones (never a silent VRML97 file called walk.glb)."""
    if path is None or str(path) == "-":
        return default
    suffix = Path(path).suffix.lower()
    fmt = EXTENSIONS.get(suffix)
    if fmt is None:
        what = f"the extension '{suffix}'" if suffix else "no extension"
        known = ", ".join(EXTENSIONS)
        raise fail(f"cannot tell the output format of '{path}': {what} names no format "
                   f"(known: {known}){did_you_mean(suffix, EXTENSIONS) if suffix else ''}",
                   hint="use one of those extensions, or give --format")
    return fmt


# Where the compiler's own nodes start in each format: every DEF we add starts with step2vrml_; the
# ones that belong with the avatar (sent once, like it) sit before it: the TouchSensor, the body
# wrapper, and the world (emit/world.py: the fixed viewpoints, the floor).
_WITH_AVATAR = r"(?:Touch|Body|Viewpoints|Floor|Path_view)"
_ADDED = {"wrl": re.compile(rf"DEF step2vrml_(?!{_WITH_AVATAR}\b)"),
          "x3dv": re.compile(rf"DEF step2vrml_(?!{_WITH_AVATAR}\b)"),
          "x3d": re.compile(rf"DEF='step2vrml_(?!{_WITH_AVATAR}')")}


def animation_part(text: str, fmt: str) -> str:
    """The part of an emitted file that the compiler added to the avatar.

    From the first line holding one of our DEF names to the end: the
    TimeSensors, interpolators, caption displays, object markers and ROUTEs,
    which follow the avatar (and its world: viewpoints and floor). That is what each further clip costs a viewer
    whose browser already holds the avatar. A file with no such node gives "".
    """
    found = _ADDED[fmt].search(text)
    if found is None:
        return ""
    return text[text.rfind("\n", 0, found.start()) + 1:]
