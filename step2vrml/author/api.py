"""The authoring page's JSON API: request parameters in, JSON-ready dicts out (the avatar, a compiled script, a named direction, the examples).

Every function returns a dict with `ok`; bad input (a script with errors, an
unreadable avatar, an unknown joint) is `ok: false` with `diagnostics`, each
carrying its position and the compiler-style text (`file:line:col: error:
message`, the source line, a caret), never an exception. The script box is
compiled as the file `script.step`: parsed, checked (every diagnostic at
once), evaluated with the standard library under tight `Limits` (a runaway
script is an error, not a hang) and emitted with the real emitters.
Each compile runs in its own budgeted worker process (`worker.py`: killed at
its CPU, memory or wall-clock budget), so a runaway script cannot stall the
server, and the worker's source cache holds its one `script.step`.
"""

from __future__ import annotations

import math
import re
import time
from functools import lru_cache

import numpy as np

from ..diagnostics import SOURCES, Diagnostic, StepError, did_you_mean, fail, format_diagnostic
from ..motion import quat
from ..motion.clockmodes import DEFAULT_CLOCKS, check_clocks
from ..motion.directions import BASE_DIRECTIONS, DIRECTION_NAMES, canonical_direction, direction
from ..resources import data_dir
from ..step.engine import Limits
from .avatars import AvatarCache, LoadedAvatar, shipped_names

SCRIPT_NAME = "script.step"  # the file name diagnostics give the script box
CLIP_NAME = "script"  # the compiled clip's name (its TimeSensor is step2vrml_script_Timer)
FORMATS = {"x3dom": None, "wrl": "wrl", "x3d": "x3d", "x3dv": "x3dv"}  # request format -> emitter
# Tighter than the command line's: a page must answer in seconds. The step bound stops an
# endless loop in about 2 s (measured: ~150k inference steps/s on a shared 2-core machine);
# every gallery example compiles well within all of them.
LIMITS = Limits(max_depth=1_000, max_steps=300_000, max_iterations=2_000,
                max_duration_s=600.0, max_keys=200_000)
MAX_SCRIPT_CHARS = 200_000
_TIMER = re.compile(r"<TimeSensor DEF='(step2vrml_[A-Za-z0-9_]+_Timer)'")
_TITLE = re.compile(r"^%\s*title:\s*(.+)$", re.MULTILINE)


def diagnostic_json(diag: Diagnostic) -> dict:
    """A diagnostic as the page shows it: position fields and the compiler-style text."""
    span = diag.span
    return {
        "severity": diag.severity, "message": diag.message, "hint": diag.hint,
        "file": span.file if span else None, "line": span.line if span else None,
        "column": span.column if span else None,
        "end_line": span.end_line if span else None, "end_column": span.end_column if span else None,
        "in_script": bool(span and span.file == SCRIPT_NAME),
        "text": format_diagnostic(diag),
    }


def failure(err: StepError, **extra) -> dict:
    return {"ok": False, "diagnostics": [diagnostic_json(d) for d in err.diagnostics], **extra}


# ---------------------------------------------------------------- avatar


def avatar_info(cache: AvatarCache, key: str) -> dict:
    """The avatar's rest scene, joint menu and viewpoints, or its load errors."""
    try:
        av = cache.get(key)
    except StepError as err:
        return failure(err)
    h = av.humanoid
    return {
        "ok": True, "key": av.key, "name": h.name, "version": h.flavour, "fragment": av.fragment,
        "joints": [{"name": j.name, "def": j.def_name, "menu": j.menu, "reset": j.reset} for j in av.joints],
        "viewpoints": [{"def": d, "description": desc} for d, desc in av.viewpoints],
        "warnings": [diagnostic_json(d) for d in av.notes],
    }


# ---------------------------------------------------------------- directions


def direction_names() -> dict:
    """The page's direction menu: the 26 base names, then their canonical `2` interpolations."""
    interpolated = [n for n in DIRECTION_NAMES if n.endswith("2") and canonical_direction(n) == n]
    return {"base": list(BASE_DIRECTIONS), "interpolated": interpolated}


def direction_rotation(cache: AvatarCache, key: str, joint: str, name: str, current: str | None) -> dict:
    """The local rotation (axis x, y, z, angle) that `turn(h, joint, name, _)` ends at, computed on the server.

    `current` is the joint's present rotation ("x y z angle"): it only picks
    the side of a half-turn, as in motion.kinematics.local_rotation_for_direction.
    """
    from ..motion.kinematics import local_rotation_for_direction

    try:
        av = cache.get(key)
        target = direction(name)
        if target is None:
            raise fail(f"unknown direction '{name}'{did_you_mean(name, DIRECTION_NAMES)}")
        joint_obj = _joint(av, joint)
        pose = {joint_obj.name: _parse_rotation(current)} if current else None
        q = local_rotation_for_direction(av.humanoid, joint_obj.name, target, pose)
    except StepError as err:
        return failure(err)
    axis, angle = quat.to_axis_angle(q)
    return {"ok": True, "rotation": [round(float(v), 6) for v in (*axis, angle)]}


def _joint(av: LoadedAvatar, name: str):
    joint = av.humanoid.joint(name)
    if joint is None:
        names = [j.name for j in av.joints]
        raise fail(f"avatar '{av.key}' has no joint '{name}'{did_you_mean(name, names)}")
    return joint


def _parse_rotation(text: str) -> np.ndarray:
    try:
        x, y, z, a = (float(v) for v in text.replace(",", " ").split())
    except ValueError:
        raise fail(f"a rotation is four numbers 'x y z angle', not '{text[:60]}'") from None
    if not all(math.isfinite(v) for v in (x, y, z, a)):
        raise fail(f"a rotation must be finite numbers, not '{text[:60]}'")
    return quat.from_axis_angle((x, y, z), a)


# ---------------------------------------------------------------- compile


def compile_request(cache: AvatarCache, payload: dict) -> dict:
    """POST /api/compile: {script, avatar, format[, clocks]} -> {ok, fragment|file, timer, duration, warnings} or
    diagnostics; `clocks` is `--clocks` ("none" or "shared"; left out: `step2vrml compile`'s default)."""

    script, key, fmt = payload.get("script"), payload.get("avatar", "default"), payload.get("format", "x3dom")
    clocks = payload.get("clocks", DEFAULT_CLOCKS["compile"])
    if not isinstance(script, str) or not isinstance(key, str) or fmt not in FORMATS:
        return failure(fail("the request needs 'script' (text), 'avatar' (a name or path) and 'format' "
                            f"(one of {', '.join(FORMATS)})"))
    try:
        check_clocks(clocks)
    except StepError as err:
        return failure(err)
    if len(script) > MAX_SCRIPT_CHARS:
        return failure(fail(f"the script is {len(script)} characters; the page takes at most {MAX_SCRIPT_CHARS}"))
    started = time.perf_counter()
    try:
        # LIMITS goes with the call: a spare was forked before the call came, and has the limits of then
        result = cache.run(_compile_safely, cache.get(key), script, fmt, clocks, LIMITS)
    except StepError as err:
        result = failure(err)
    result["compile_ms"] = round((time.perf_counter() - started) * 1000.0, 1)
    return result


WARM_SCRIPT = "turn(h, r_shoulder, right_up, slow)."


def warm(av: LoadedAvatar) -> None:
    """Compile a small script onto `av` once per format in this (the server's) process, so the emit memo
    holds the avatar's written part (emit/avatar_text.py) for every worker forked from it afterwards."""
    from ..emit import avatar_text

    avatar_text.EAGER = True
    try:
        for fmt in FORMATS:
            _compile(av, WARM_SCRIPT, fmt)
    finally:
        avatar_text.EAGER = False


def _compile_safely(av: LoadedAvatar, script: str, fmt: str, clocks: str, limits: Limits = LIMITS) -> dict:
    """_compile in the worker process: its errors as the page's JSON (formatted where the sources are)."""
    try:
        return _compile(av, script, fmt, clocks, limits)
    except StepError as err:
        return failure(err)
    except RecursionError:  # the bounds normally stop a runaway first; never a traceback on the page
        return failure(fail("the script nests too deeply to compile", hint="the limit is Limits.max_depth"))


def _compile(av: LoadedAvatar, script: str, fmt: str, clocks: str = DEFAULT_CLOCKS["compile"],
             limits: Limits = LIMITS) -> dict:
    from ..check import check
    from ..emit import EmitOptions, emit
    from ..emit.x3dom import x3dom_scene_fragment
    from ..evaluate import evaluate
    from ..motion.reduce import Reduction
    from ..step.library import stdlib_programs
    from ..step.parser import parse

    SOURCES.add(SCRIPT_NAME, script)
    program = parse(script, SCRIPT_NAME)
    library = stdlib_programs()
    found = check(program, av.humanoid, library=library)
    if any(d.severity == "error" for d in found):
        raise StepError(found)
    animation = evaluate(program, av.humanoid, library=library, limits=limits, name=CLIP_NAME,
                         reduction=Reduction(clocks=clocks))
    from .collide import body_passes

    warnings = list(av.notes) + list(animation.warnings) + body_passes(av.humanoid, animation)
    options = EmitOptions(loop=True, start="load", title="step2vrml author: script.step")
    out: dict = {"ok": True, "duration": round(animation.duration, 5), "format": fmt,
                 "tracks": len(animation.tracks)}
    if FORMATS[fmt] is None:
        fragment = x3dom_scene_fragment(av.scene, av.humanoid, [animation], options, [])
        out["fragment"] = fragment
        out["timer"] = next(t for t in _TIMER.findall(fragment) if t != "step2vrml_Loader")
    else:
        out["file"] = emit(FORMATS[fmt], av.scene, av.humanoid, [animation], options, warnings)
        out["filename"] = f"script.{fmt}"
    out["warnings"] = [diagnostic_json(d) for d in warnings]
    return out


# ---------------------------------------------------------------- examples


@lru_cache(maxsize=1)
def examples() -> tuple[dict, ...]:
    """Every gallery/**/*.step: {path (relative to gallery/), category, heading, title}, by category then path.

    The category is the gallery manifest's for the entry that plays the script
    (its heading as the gallery index shows it); a script no entry names keeps
    its folder's name. Categories come in the gallery index's order.
    """
    try:
        root = data_dir("gallery")
    except FileNotFoundError:
        return ()
    from ..gallery.manifest import CATEGORIES

    by_script = _manifest_categories(root)
    out = []
    for path in sorted(root.rglob("*.step")):
        rel = path.relative_to(root).as_posix()
        head = path.read_text(encoding="utf-8", errors="replace")[:2000]
        title = _TITLE.search(head)
        category = by_script.get(path.resolve()) or (rel.split("/")[0] if "/" in rel else "other")
        out.append({"path": rel, "category": category, "heading": CATEGORIES.get(category, category),
                    "title": title.group(1).strip() if title else path.stem})
    order = list(CATEGORIES)
    out.sort(key=lambda e: (order.index(e["category"]) if e["category"] in order else len(order),
                            e["category"], e["path"]))
    return tuple(out)


def _manifest_categories(root) -> dict:
    """script path (resolved) -> the category of the first manifest entry that plays it; {} when unreadable."""
    from ..gallery.manifest import load_manifests, manifest_files

    try:
        entries = load_manifests(manifest_files(root))
    except StepError:
        return {}
    found: dict = {}
    for e in entries:
        if e.script is not None and e.kind == "step":
            found.setdefault(e.script.resolve(), e.category)
    return found


def example_text(rel: str) -> dict:
    """One example's STEP text; only the listed files are served (no path walks out of gallery/)."""
    known = {e["path"]: e for e in examples()}
    if rel not in known:
        return failure(fail(f"no example '{rel}'{did_you_mean(rel, known)}"))
    text = (data_dir("gallery") / rel).read_text(encoding="utf-8")
    return {"ok": True, **known[rel], "text": text}


def page_context(default_avatar: str) -> dict:
    """What the page template needs besides its static files."""
    avatars = shipped_names()
    if default_avatar not in avatars:
        avatars.append(default_avatar)  # a path given with -a
    from ..emit.x3dom_safe import allow_list  # noqa: PLC0415

    return {"avatars": avatars, "default_avatar": default_avatar, "directions": direction_names(),
            "x3dom_allow_list": allow_list(),
            "speeds": ["fast", "very_fast", "intermedium", "slow", "very_slow"]}
