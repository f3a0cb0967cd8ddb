#!/usr/bin/env python3
"""Nothing in (the tables in this folder), the shipped avatars out: hanim_models/{default,second,loa1}.{wrl,x3d}.

    python hanim_models/generate.py           # (re)write the six files
    python hanim_models/generate.py --check   # exit 1 if any committed file differs

The output is deterministic: the same tables give byte-identical files.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:  # the helper modules sit next to this script
    sys.path.insert(0, str(HERE))
sys.dont_write_bytecode = True  # no __pycache__ in the data folder the wheel ships

from step2vrml.avatar.vrml_writer import write_vrml  # noqa: E402
from step2vrml.avatar.x3d_writer import write_x3d  # noqa: E402

from bodies import BODIES  # noqa: E402
from scenes import vrml_scene, x3d_scene  # noqa: E402


def render(key: str) -> dict[str, str]:
    """File name -> text for one body, both encodings."""
    body = BODIES[key]()
    return {f"{key}.wrl": write_vrml(vrml_scene(body)), f"{key}.x3d": write_x3d(x3d_scene(body))}


def render_all(keys=None) -> dict[str, str]:
    files: dict[str, str] = {}
    for key in keys or BODIES:
        files.update(render(key))
    return files


def stale(files: dict[str, str], folder: Path) -> list[str]:
    """Names whose committed text differs from `files` (or is missing)."""
    out = []
    for name, text in files.items():
        path = folder / name
        if not path.is_file() or path.read_text(encoding="utf-8") != text:
            out.append(name)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="report files that differ; write nothing")
    parser.add_argument("--out", type=Path, default=HERE, help="folder to write to (default: hanim_models/)")
    parser.add_argument("bodies", nargs="*", metavar="BODY", help=f"which bodies: {', '.join(BODIES)} (default: all)")
    args = parser.parse_args(argv)
    unknown = [b for b in args.bodies if b not in BODIES]
    if unknown:
        parser.error(f"no body named {unknown[0]!r}; the bodies are {', '.join(BODIES)}")
    files = render_all(args.bodies)
    if args.check:
        differ = stale(files, args.out)
        for name in differ:
            print(f"{args.out / name}: out of date; run hanim_models/generate.py", file=sys.stderr)
        return 1 if differ else 0
    args.out.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (args.out / name).write_text(text, encoding="utf-8", newline="\n")
        print(f"wrote {args.out / name} ({len(text.encode('utf-8')) // 1024} KB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
