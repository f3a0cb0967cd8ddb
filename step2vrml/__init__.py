"""step2vrml: a STEP script and an H-Anim avatar in, a standalone VRML97/X3D animation (or X3DOM page, or JSON) out.

    >>> import step2vrml
    >>> text = step2vrml.compile_script("walk.step", "default", format="x3d")

`compile_script` is the whole pipeline: parse (step/parser.py), load the
avatar (avatar/loader.py), evaluate to keyframe tracks (evaluate.py), emit
(emit/). Imports happen inside it, so `import step2vrml` stays cheap.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["compile_script"]

_EMIT_OPTIONS = {"loop", "start", "strip_animation", "title", "x3dom", "width", "height", "caption_size",
                 "fps"}


def compile_script(script_path_or_text, avatar, *, format: str = "wrl", **options) -> str:
    """Compile a script (a path, or STEP text) onto `avatar` (a path, a shipped name,
    `(scene, humanoids)` from `load_avatar`, or several humanoids: a list of `avatar.cast.Place`
    or `(scene, cast)` from `avatar.cast.build_cast`); `options` are evaluate()'s (entry, seed, tempo,
    objects, library, strict, name; the stdlib is the default library) and EmitOptions' fields."""
    from .avatar.loader import load_avatar as load_standalone_avatar
    from .inputs import read_script
    from .emit import EmitOptions, emit
    from .evaluate import evaluate
    from .step.library import stdlib_programs
    from .step.parser import parse

    emit_options = EmitOptions(**{k: options.pop(k) for k in list(options) if k in _EMIT_OPTIONS})
    is_path = isinstance(script_path_or_text, Path) or _names_file(script_path_or_text)
    text, filename = read_script(str(script_path_or_text)) if is_path else (script_path_or_text, "<script>")
    options.setdefault("library", stdlib_programs())
    if isinstance(avatar, list):
        from .avatar.cast import build_cast

        avatar = build_cast(avatar, load_standalone_avatar)
    scene, humanoids = avatar if isinstance(avatar, tuple) else load_standalone_avatar(str(avatar))
    from .avatar.cast import Cast

    humanoid = humanoids if isinstance(humanoids, Cast) else humanoids[0]
    animation = evaluate(parse(text, filename), humanoid.members if isinstance(humanoid, Cast) else humanoid,
                         **options)
    return emit(format, scene, humanoid, [animation], emit_options)


def _names_file(text: str) -> bool:
    if "\n" in text or len(text) > 1024:  # STEP text, never a path (and too long for stat)
        return False
    try:
        return Path(text).is_file()
    except OSError:
        return False
