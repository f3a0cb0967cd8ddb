"""Fuzzing kit shared by tests/test_fuzz.py and bench/fuzz.py: seed inputs and a mutator in, the exception a reader let escape out.

Each reader (STEP parser + evaluator, VRML, X3D, gallery manifest, SRT) gets
bytes; the only exception it may raise is StepError (a located diagnostic).
`run_one` returns any other exception, which is a bug: a traceback a user
would see.
"""

from __future__ import annotations

import random
import tempfile
from functools import lru_cache
from pathlib import Path

from step2vrml.diagnostics import StepError

ROOT = Path(__file__).resolve().parent.parent

SEEDS: dict[str, list[bytes]] = {
    "step": [
        b"turn(h, r_shoulder, front, fast), wait(0.5).\n",
        b"script(wave(H), seq([turn(H, r_elbow, up, fast), wait(1)])) :- true.\nrepeat(wave(h), 2).\n",
        b"p(N, L) :- numlist(1, N, L).\nscript(x(h), wait(T)) :- p(3, L), length(L, N), T is N / 2.\nx(h).\n",
        b"say(h, \"hello\"), par([turn(h, l_shoulder, front, slow), move(h, 0.1, 0, 0, 1)]).\n",
        b"until(wait(0.1), (X = 1, X > 0)).\nif_then_else(1 < 2, wait(1), wait(2)).\n",
    ],
    "vrml": [b"#VRML V2.0 utf8\nDEF H Humanoid { name \"h\" humanoidBody [ DEF hanim_root Joint { name \"HumanoidRoot\" "
             b"center 0 1 0 children [ Segment { name \"pelvis\" } ] } ] joints [ USE hanim_root ] }\n"],
    "x3d": [b"<?xml version='1.0'?><X3D profile='Immersive' version='3.3'><Scene><HAnimHumanoid name='h' "
            b"version='2.0'><HAnimJoint DEF='hanim_root' name='humanoid_root' containerField='skeleton' "
            b"center='0 1 0'/></HAnimHumanoid></Scene></X3D>\n"],
    "manifest": [b"[[entry]]\nid = \"wave\"\ntitle = \"Wave\"\ncategory = \"thesis\"\nscript = \"wave.step\"\n"
                 b"avatars = [\"default\"]\nrepeat = 2\n"],
    "srt": [b"1\n00:00:01,000 --> 00:00:02,500\nkalimera\n\n2\n00:00:03,000 --> 00:00:04,000\n<i>efharisto</i>\n"],
}
_SUFFIXES = {"step": (".step",), "vrml": (".wrl", ".x3dv"), "x3d": (".x3d",), "manifest": (".toml",),
             "srt": (".srt",)}


def corpus_seeds(max_bytes: int = 8_000) -> dict[str, list[bytes]]:
    """SEEDS plus the small files of the repository's test cases and gallery, by reader (for the bench)."""
    out = {kind: list(seeds) for kind, seeds in SEEDS.items()}
    for folder in ("tests/cases", "gallery"):
        for path in sorted((ROOT / folder).rglob("*")):
            for kind, suffixes in _SUFFIXES.items():
                if path.suffix in suffixes and path.is_file() and path.stat().st_size <= max_bytes:
                    out[kind].append(path.read_bytes())
    return out


_TOKENS = [b"(", b")", b"[", b"]", b",", b".", b"'", b"\"", b"\\", b"repeat(", b"wait(0)", b"0x", b"9" * 320,
           b"1e999", b"-", b":-", b"\x00", b"\xff", b"\x1f\x8b", b"{", b"}", b"<", b">", b"DEF ", b"USE ",
           b"\n", b"-->", b"=", b"[[entry]]", b"entry = [1]", b"f(" * 300, b"\xce\xba", b" 1e999 ", b" nan ",
           b" inf ", b" " + b"9" * 400 + b" "]


def mutate(data: bytes, rng: random.Random) -> bytes:
    """One to four random edits: flip, insert a hostile token, delete or duplicate a slice."""
    out = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        op = rng.randrange(4)
        i = rng.randrange(len(out) + 1)
        if op == 0 and out:
            out[min(i, len(out) - 1)] = rng.randrange(256)
        elif op == 1:
            out[i:i] = rng.choice(_TOKENS)
        elif op == 2:
            del out[i:i + rng.randint(1, 16)]
        else:
            j = min(len(out), i + rng.randint(1, 32))
            out[i:i] = out[i:j] * rng.randint(1, 3)
    return bytes(out)


@lru_cache(maxsize=1)
def _humanoid():
    from step2vrml.avatar.loader import load_avatar

    return load_avatar("default")[1][0]


@lru_cache(maxsize=1)
def _library():
    from step2vrml.step.library import stdlib_programs

    return stdlib_programs()


def _step(data: bytes, folder: Path) -> None:
    from step2vrml.evaluate import evaluate
    from step2vrml.inputs import decode_utf8
    from step2vrml.step.engine import Limits
    from step2vrml.step.parser import parse

    text = decode_utf8(data, "fuzz.step", "script")
    program = parse(text, "fuzz.step")
    evaluate(program, _humanoid(), library=_library(), limits=Limits(max_steps=20_000, max_iterations=2_000))


def _file_reader(suffix: str, read):
    def run(data: bytes, folder: Path) -> None:
        path = folder / f"fuzz{suffix}"
        path.write_bytes(data)
        read(path)

    return run


# The bench also builds the humanoids of each avatar (find_humanoids), which finds bugs past
# the readers; the suite's fuzz test stays with the readers.
FIND_HUMANOIDS = False


def _avatar(scene) -> None:
    if FIND_HUMANOIDS:
        from step2vrml.avatar.humanoid import find_humanoids

        find_humanoids(scene)


def _vrml(path: Path) -> None:
    from step2vrml.avatar.vrml_reader import load_vrml

    _avatar(load_vrml(path))


def _x3d(path: Path) -> None:
    from step2vrml.avatar.x3d_reader import load_x3d

    _avatar(load_x3d(path))


def _manifest(path: Path) -> None:
    from step2vrml.gallery.manifest import load_manifest

    load_manifest(path)


def _srt(path: Path) -> None:
    from step2vrml.srt import read_srt

    read_srt(path)


READERS = {
    "step": _step,
    "vrml": _file_reader(".wrl", _vrml),
    "x3d": _file_reader(".x3d", _x3d),
    "manifest": _file_reader(".toml", _manifest),
    "srt": _file_reader(".srt", _srt),
}


def run_one(kind: str, data: bytes, folder: Path | None = None) -> BaseException | None:
    """Feed one input to a reader; the exception it let escape (anything but StepError), else None."""
    if folder is None:
        with tempfile.TemporaryDirectory() as tmp:
            return run_one(kind, data, Path(tmp))
    try:
        READERS[kind](data, folder)
    except StepError:
        return None
    except Exception as exc:  # noqa: BLE001 - every other exception is what we are looking for
        return exc
    return None
