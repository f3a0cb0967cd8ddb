"""Nothing in, bitrate figures printed out: kbps (gzip) of the animation part, angle mode vs mm mode, and the largest errors a player shows.

Three clips on the default avatar: the walk (gallery/body/walk.step), ten
signed words (`sign_text` of the first ten single-word, non-function,
non-numeral lexicon keys in sorted order) and one fingerspelled word. Each
is evaluated with `--reduce angle:0.5` (the old rule), `--reduce mm:2` (the
default: every point of each joint's chain within 2 mm) and nearly
unreduced (`angle:1e-6`, the reference); `mm:2/shared` is mm:2 with shared
clocks (`--clocks shared`: the eased moves' timing in ScalarInterpolators,
clocking.py), played through the clock's ROUTE as a player does; `*` marks
the line each clip's command writes with no options. For each mode: gzip bytes of
`emit.animation_part` of the VRML file per second of clip, in kbit/s; and,
from the numbers as written in that file (read back, so the rounding
counts), interpolated as a player does, against the reference at its keys
and at 120 Hz:
- `chain mm`: the largest chord a joint's own rotation error sweeps at its
  chain's reach (`motion.reduce.chain_reach`: the rule mm mode keeps);
- `deg`: the largest angle error of any joint;
- `world mm`: the largest displacement of any joint centre or segment end
  in the body (forward kinematics: the parents' errors add up);
- `foot mm` (the walk): the largest displacement of the ankles and toes.

Then, for the last mode, where the gzip bytes go: the animation part's lines
by what they are (clock keys and keyValues, joint keys and keyValues, the
interpolators' DEF lines, ROUTEs, caption nodes, the rest), each with its
characters, its gzip bytes alone, and its *marginal* bytes (the whole part's
gzip size minus that without those lines: what they cost beside the rest).

    python bench/bitrate.py [MODE[/shared] ...]    (default: angle:0.5 mm:2 mm:2/shared; e.g. mm:4 mm:8)
"""

from __future__ import annotations

import dataclasses
import gzip
import math
import re
import sys
from pathlib import Path

import numpy as np

from step2vrml.avatar.loader import load_avatar
from step2vrml.emit import EmitOptions, animation_part, emit
from step2vrml.evaluate import evaluate
from step2vrml.motion import quat
from step2vrml.motion.clockmodes import DEFAULT_CLOCKS
from step2vrml.motion.reduce import Reduction, chain_reach
from step2vrml.sign import Lexicon, gsl_library, sign_text
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse

ROOT = Path(__file__).resolve().parent.parent
WALK = ROOT / "gallery" / "body" / "walk.step"
MODES = ("angle:0.5", "mm:2", "mm:2/shared")
REFERENCE = "angle:0.000001"
_INTERP = re.compile(r"DEF step2vrml_clip_(\w+)_Rot OrientationInterpolator \{\s*key \[([^\]]*)\]\s*keyValue \[([^\]]*)\]")
_SCALAR = re.compile(r"DEF step2vrml_clip_(\w+) ScalarInterpolator \{\s*key \[([^\]]*)\]\s*keyValue \[([^\]]*)\]")
_FRACTION = re.compile(r"ROUTE step2vrml_clip_(\w+)\.\w+ TO step2vrml_clip_(\w+)\.set_fraction")


def _slerped(times: np.ndarray, rotations: np.ndarray, at: np.ndarray) -> np.ndarray:
    """(len(at), 4) what a player shows of the keys (times, rotations) at the times `at`."""
    k = np.clip(np.searchsorted(times, at, side="right"), 1, len(times) - 1) if len(times) > 1 else None
    if k is None:
        return np.tile(rotations[0], (len(at), 1))
    a, b = rotations[k - 1], rotations[k]
    dt = times[k] - times[k - 1]
    u = np.clip(np.where(dt > 0, (at - times[k - 1]) / np.where(dt > 0, dt, 1.0), 1.0), 0.0, 1.0)
    d = np.einsum("ij,ij->i", a, b)
    b = np.where((d < 0)[:, None], -b, b)
    theta = np.arccos(np.clip(np.abs(d), 0.0, 1.0))
    s = np.sin(theta)
    near = s < 1e-9
    wa = np.where(near, 1 - u, np.sin((1 - u) * theta) / np.where(near, 1.0, s))
    wb = np.where(near, u, np.sin(u * theta) / np.where(near, 1.0, s))
    out = wa[:, None] * a + wb[:, None] * b
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def _written(text: str, duration: float) -> dict[str, tuple[np.ndarray, np.ndarray, object]]:
    """Joint name -> (times, quaternions, warp) read back from the VRML animation part's numbers; warp:
    clip seconds -> the time the track's keys are in, following its set_fraction's ROUTE back to the Timer
    through any ScalarInterpolators (a shared clock and the clip's seconds), as a player plays it."""
    scalars = {name: (np.array(key.split(), dtype=float), np.array(value.split(), dtype=float))
               for name, key, value in _SCALAR.findall(text)}
    source = {to: src for src, to in _FRACTION.findall(text)}

    def played(name: str, at: np.ndarray) -> np.ndarray:  # the set_fraction node `name` gets at clip seconds
        src = source[name]
        if src == "Timer":
            return at / duration
        return np.interp(played(src, at), *scalars[src])

    out = {}
    for name, key, value in _INTERP.findall(text):
        keys = np.array(key.split(), dtype=float)
        aa = np.array(value.split(), dtype=float).reshape(-1, 4)
        axis = aa[:, :3] / np.linalg.norm(aa[:, :3], axis=1, keepdims=True)
        half = 0.5 * aa[:, 3:]
        out[name] = (keys, np.hstack([np.cos(half), np.sin(half) * axis]),
                     lambda at, n=name + "_Rot": played(n, at))
    return out


def _world(humanoid, pose: dict[str, np.ndarray], n: int) -> dict[str, np.ndarray]:
    """Point name -> (n, 3) body-frame positions of every joint centre and segment end under `pose`."""
    rot: dict[str, np.ndarray] = {}
    pos: dict[str, np.ndarray] = {}
    out = {}
    ident = np.tile(quat.identity(), (n, 1))

    def turn(q, v):  # rows of q applied to rows (or one) v
        u, w = q[:, 1:], q[:, :1]
        v = np.broadcast_to(v, u.shape)
        uv = np.cross(u, v)
        return v + 2.0 * w * uv + 2.0 * np.cross(u, uv)

    def visit(name):
        if name in rot:
            return
        joint = humanoid.joints[name]
        local = pose.get(name, ident)
        if joint.parent is None:
            rot[name], pos[name] = local, np.tile(np.asarray(joint.center, float), (n, 1))
        else:
            visit(joint.parent)
            parent = humanoid.joints[joint.parent]
            rot[name] = quat.mul(rot[joint.parent], local)
            pos[name] = pos[joint.parent] + turn(rot[joint.parent], np.asarray(joint.center - parent.center, float))
        out[name] = pos[name]
        if joint.segment_length and joint.rest_direction is not None:
            out[name + ":end"] = pos[name] + turn(rot[name], joint.segment_length * np.asarray(joint.rest_direction))

    for name in humanoid.joints:
        visit(name)
    return out


def _errors(written, reference, humanoid, reaches) -> tuple[float, float, float, float]:
    """(chain mm, deg, world mm, foot mm) of the written tracks against the reference's."""
    at = np.union1d(np.arange(0.0, reference.duration, 1 / 120.0), [reference.duration])
    chain = deg = 0.0
    got_pose, ref_pose = {}, {}
    for name, ref in reference.tracks.items():
        at_all = np.union1d(at, ref.times)
        want = _slerped(ref.times, ref.rotations, at_all)
        times, rots, warp = written.get(name, (np.zeros(1), ref.rotations[:1], lambda at: at))  # a dropped track stays
        got = _slerped(times, rots, warp(at_all))
        angles = quat.angles_between(got, want)
        deg = max(deg, math.degrees(float(np.max(angles))))
        chain = max(chain, 2000.0 * reaches.get(name, 0.0) * float(np.max(np.sin(0.5 * angles))))
        got_pose[name], ref_pose[name] = _slerped(times, rots, warp(at)), _slerped(ref.times, ref.rotations, at)
    a, b = _world(humanoid, got_pose, len(at)), _world(humanoid, ref_pose, len(at))
    moved = {k: 1000.0 * float(np.max(np.linalg.norm(a[k] - b[k], axis=1))) for k in a}
    feet = [v for k, v in moved.items() if re.search(r"ankle|metatarsal|tarsal|toe", k)]
    return chain, deg, max(moved.values()), max(feet, default=0.0)


def _kinds(text: str) -> list[tuple[str, str]]:
    """(kind, line) of each line of a VRML animation part (the module docstring's kinds)."""
    out, node, field = [], "other", None
    for line in text.splitlines(keepends=True):
        s = line.strip()
        header = re.match(r"DEF (\S+) (\w+) \{", s)
        if s.startswith("ROUTE"):
            kind = "ROUTEs"
        elif header:
            name, type_ = header.groups()
            node = ("caption" if "_Caption" in name else "clock" if type_ == "ScalarInterpolator" and "_Clock" in name
                    else "joint" if type_ == "OrientationInterpolator" else "other")
            kind, field = ("caption nodes" if node == "caption" else "DEF lines"), None
        else:
            opened = re.match(r"(key|keyValue) \[", s)
            field = opened.group(1) if opened else field
            kind = (f"{node} {field}s" if field and node in ("clock", "joint")
                    else "caption nodes" if node == "caption" else "other")
            if field and s.endswith("]"):
                field = None
        out.append((kind, line))
    return out


def _breakdown(text: str) -> None:
    """Print where the gzip bytes of an animation part go (module docstring)."""
    gz = lambda t: len(gzip.compress(t.encode("utf-8"), 9, mtime=0))  # noqa: E731
    lines, total = _kinds(text), gz(text)
    print(f"  {'bytes by kind':22} {'chars':>7} {'alone':>7} {'marginal':>8} {'share':>6}")
    rows = []
    for kind in {k for k, _ in lines}:
        mine = "".join(line for k, line in lines if k == kind)
        rows.append((total - gz("".join(line for k, line in lines if k != kind)), kind, len(mine), gz(mine)))
    for marginal, kind, chars, alone in sorted(rows, reverse=True):
        print(f"  {kind:22} {chars:7d} {alone:7d} {marginal:8d} {marginal / total:6.0%}")


def _emitted(animation, scene, humanoid) -> str:
    text = emit("wrl", scene, humanoid, [animation], EmitOptions(loop=True, start="load", title="bitrate"), [])
    return animation_part(text, "wrl")


def _words(lexicon) -> list[str]:
    return [k[0] for k, g in sorted(lexicon.index.items())
            if len(k) == 1 and k[0].isalpha() and not lexicon.entries[g].function_word][:10]


def _clips(humanoid, lexicon):
    """(label, the command that makes it, reduction -> Animation) per clip."""
    walk = parse(WALK.read_text(encoding="utf-8"), str(WALK))
    yield "walk", "compile", lambda r: evaluate(walk, humanoid, library=stdlib_programs(), reduction=r)
    words = _words(lexicon)
    for label, text in (("ten signed words", " ".join(words)), ("fingerspelled word", "Ζαχαρίας")):
        program = parse(sign_text(text, humanoid, lexicon=lexicon).program, "<sign>")
        yield label, "sign", lambda r, p=program: evaluate(p, humanoid, tempo=60.0, library=gsl_library(),
                                                           reduction=r)


def _is_default(mode: str, command: str) -> bool:
    """Whether MODE[/clocks] is what `command` writes with no options (--reduce mm:2, its --clocks)."""
    rule, _, clocks = mode.partition("/")
    return Reduction.parse(rule) == Reduction.parse("mm:2") and (clocks or "none") == DEFAULT_CLOCKS[command]


def main(modes: tuple[str, ...] = MODES) -> None:
    scene, humanoids = load_avatar("default")
    humanoid = humanoids[0]
    reaches = chain_reach(humanoid.joints)
    lexicon = Lexicon.load()
    print("ten words:", _words(lexicon))
    print(f"{'clip':20} {'mode':12} {'s':>6} {'keys':>6} {'gzip B':>7} {'kbps':>6} "
          f"{'chain mm':>8} {'deg':>6} {'world mm':>8} {'foot mm':>7}")
    for label, command, run in _clips(humanoid, lexicon):
        reference = run(Reduction.parse(REFERENCE))
        rates, text = [], ""
        for mode in modes:
            rule, _, clocks = mode.partition("/")
            anim = run(dataclasses.replace(Reduction.parse(rule), clocks=clocks or "none"))
            text = _emitted(anim, scene, humanoid)
            size = len(gzip.compress(text.encode("utf-8"), 9, mtime=0))
            kbps = 8 * size / 1000.0 / anim.duration
            keys = sum(len(t.times) for t in anim.tracks.values()) + sum(len(c.times) for c in anim.clocks.values())
            chain, deg, world, foot = _errors(_written(text, anim.duration), reference, humanoid, reaches)
            rates.append(kbps)
            shown = mode + ("*" if _is_default(mode, command) else "")
            print(f"{label:20} {shown:12} {anim.duration:6.2f} {keys:6d} {size:7d} {kbps:6.2f} "
                  f"{chain:8.2f} {deg:6.2f} {world:8.2f} {foot:7.2f}")
        if len(rates) > 1:
            print(f"{label:20} {'ratio':12} {'':6} {'':6} {'':7} {rates[-1] / rates[0]:6.2f}  "
                  f"({modes[-1]} / {modes[0]})")
        if len(rates) > 2:
            print(f"{label:20} {'ratio':12} {'':6} {'':6} {'':7} {rates[-1] / rates[-2]:6.2f}  "
                  f"({modes[-1]} / {modes[-2]})")
        _breakdown(text)


    print(f"* the command's default (walk: compile --clocks {DEFAULT_CLOCKS['compile']}; the words: "
          f"sign --clocks {DEFAULT_CLOCKS['sign']})")


if __name__ == "__main__":
    main(tuple(sys.argv[1:]) or MODES)
