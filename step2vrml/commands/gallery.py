"""`step2vrml gallery [SRC] -o SITE [--x3dom DIR|URL] [--avatar NAME ...]`: a gallery folder in, a static web site (and a summary on stderr) out.

SRC defaults to the shipped gallery/ folder. The build is incremental
(SITE/.build-state.json); broken entries are reported in compiler style and
listed on the index as failed, and the exit status is then 1 (0 when every
entry built). A bad SRC, SITE or --x3dom is an error (exit 2).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..diagnostics import fail


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("src", nargs="?", metavar="SRC",
                        help="gallery folder with manifest.toml (default: the shipped gallery/)")
    parser.add_argument("-o", "--output", required=True, metavar="SITE", help="site folder to build into")
    parser.add_argument("--x3dom", metavar="DIR|URL",
                        help="X3DOM: copy x3dom.js/x3dom.css from DIR (default node_modules/x3dom) "
                             "or link them from URL")
    parser.add_argument("--avatar", action="append", metavar="NAME",
                        help="compile every entry for this avatar (repeatable) instead of the manifest's")
    parser.add_argument("--manifest", action="append", type=Path, metavar="FILE",
                        help="read only this manifest (repeatable; default: every SRC/*.toml)")
    parser.add_argument("--no-thumbnails", action="store_true",
                        help="do not take stills in a headless browser")
    parser.add_argument("--force", action="store_true",
                        help="rebuild every entry (the rebuild check does not see compiler source edits)")
    parser.add_argument("--lang", choices=("el", "en"),
                        help="the language of every page (default: Greek on the index and the sign-language "
                             "pages, English on the body-movement and thesis pages)")
    parser.add_argument("--lexicon", metavar="LEXICON",
                        help="add a page per sign of a notation lexicon (a HamNoSys JSON file like the "
                             "Dicta-Sign GSL one, or a folder of .sigml), in their own category")
    parser.add_argument("--gloss", action="append", metavar="GLOSS",
                        help="with --lexicon: only the signs with this gloss (repeatable)")
    parser.add_argument("-j", "--jobs", type=int, metavar="N",
                        help="compile the changed entries in N worker processes (default: one per core; "
                             "1: in this process); the site's bytes do not depend on N")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from ..gallery.build import build_site
    from ..resources import data_dir

    src = Path(args.src) if args.src else data_dir("gallery")
    if not src.is_dir():
        raise fail(f"gallery folder '{src}' does not exist")
    if args.gloss and not args.lexicon:
        raise fail("--gloss chooses signs of a --lexicon: give the lexicon too")
    if args.jobs is not None and args.jobs < 1:
        raise fail(f"--jobs {args.jobs}: give at least 1")
    site = Path(args.output)
    if site.exists() and not site.is_dir():
        raise fail(f"cannot build into '{site}': it is a file")
    report = build_site(src, site, x3dom=args.x3dom, avatars=args.avatar, manifests=args.manifest,
                        thumbnails_on=not args.no_thumbnails, progress=not args.quiet,
                        force=args.force, lang=args.lang, lexicon=args.lexicon, glosses=args.gloss,
                        jobs=args.jobs)
    total = len(report.built) + len(report.skipped) + len(report.failed)
    print(f"gallery: {total} entries in {site}: {len(report.built)} built, {len(report.skipped)} unchanged, "
          f"{len(report.failed)} failed; {len(report.written)} files written", file=sys.stderr)
    for entry_id, note in sorted(report.thumbnail_notes.items()):
        print(f"gallery: {entry_id}: {note}", file=sys.stderr)
    return 1 if report.failed else 0
