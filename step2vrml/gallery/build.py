"""A gallery folder (manifests and scripts) and a site folder in; the static site (index, one page set per entry, downloads, plots, stills) written incrementally out.

Incremental: each entry's inputs (its manifest table, script bytes, library
and avatar file bytes) and the build's own inputs (step2vrml's version, the
code stamp: a hash of its Python source, the STEP library, templates, X3DOM
mode) are hashed; the key and what the entry produced are kept in
SITE/.build-state.json. An entry whose key did not change and whose files
are all there is skipped. Every file is written only when its bytes differ
(`_Writer`), and the index and the highlighting CSS are rendered only when
what they are made from changed (`_Writer.derived`), so a build without
changes rewrites nothing, leaves every mtime alone and imports neither the
compiler nor jinja2 (bench/gallery_speed.py: well under a second).

A broken entry (bad manifest values, a script that does not parse or
evaluate) is printed in compiler style (file:line:col) and listed on the
index as failed; the other entries still build.
"""

from __future__ import annotations

import gzip
import hashlib
import importlib
import json
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from ..diagnostics import StepError, fail, format_diagnostic
from ..output import write_output
from ..resources import X3DOM_FILES, data_dir, default_x3dom_dir
from . import parallel, rebuild, thumbnails
from .gzip_size import GzipSizes
from .i18n import catalogue, page_language, search_key
from .manifest import CATEGORIES, Entry, load_manifests, manifest_files
from .rebuild import STATE_FILE, STATE_VERSION

if TYPE_CHECKING:
    from .compiler import Compiled, Workshop


class _OnUse:
    """A module imported at its first attribute use: an unchanged rebuild compiles nothing, so it
    need not import the compiler, the emitters and numpy (about half a second)."""

    def __init__(self, name: str) -> None:
        self._name = name

    def __getattr__(self, attr: str):
        return getattr(importlib.import_module(self._name), attr)


plots = _OnUse("step2vrml.gallery.plots")
pages = _OnUse("step2vrml.gallery.pages")
_compiler = _OnUse("step2vrml.gallery.compiler")


def animation_part(text: str, fmt: str) -> str:
    """emit.animation_part (imported on use, as above)."""
    from ..emit import animation_part as part

    return part(text, fmt)


def avatar_label(avatar: str) -> str:
    """compiler.avatar_label (imported on use, as above)."""
    return _compiler.avatar_label(avatar)


STATIC_FILES = ("gallery.css", "gallery.js", "index.js", "hamnosys.css", "fonts/HamNoSysUnicode.ttf",
                "fonts/LICENSE-HamNoSysUnicode.txt", "fonts/README.md")


@dataclass
class BuildReport:
    """What one build did."""

    built: list[str] = field(default_factory=list)  # entry ids compiled this time
    skipped: list[str] = field(default_factory=list)  # entry ids whose inputs did not change
    failed: dict[str, str] = field(default_factory=dict)  # entry id -> formatted diagnostic
    written: list[str] = field(default_factory=list)  # site-relative paths whose bytes changed
    thumbnail_notes: dict[str, str] = field(default_factory=dict)  # entry id -> why it has no still


class _Writer:
    """Writes site files only when their bytes change; records what it wrote and what exists."""

    def __init__(self, site: Path, report: BuildReport, made: dict | None = None) -> None:
        self.site, self.report = site, report
        self.made_before = made or {}  # the last build's `made`
        self.made: dict[str, list[str]] = {}  # rel -> [key of its inputs, sha256 of its bytes]

    def derived(self, rel: str, key: str, make) -> None:
        """Write make()'s bytes at `rel` unless the last build made that file from the same `key`
        and it is still there, unchanged (then make, and what it imports, is never called)."""
        before, target = self.made_before.get(rel), self.site / rel
        if before and before[0] == key and target.is_file() and \
                hashlib.sha256(target.read_bytes()).hexdigest() == before[1]:
            self.made[rel] = before
            return
        data = make()
        data = data.encode("utf-8") if isinstance(data, str) else data
        self.write(rel, data)
        self.made[rel] = [key, hashlib.sha256(data).hexdigest()]

    def write(self, rel: str, data: str | bytes) -> None:
        data = data.encode("utf-8") if isinstance(data, str) else data
        target = self.site / rel
        if target.is_file() and target.read_bytes() == data:
            return
        target.parent.mkdir(parents=True, exist_ok=True)
        write_output(data, target)
        self.report.written.append(rel)


def build_site(src: Path, site: Path, *, x3dom: str | None = None, avatars: list[str] | None = None,
               manifests: list[Path] | None = None, thumbnails_on: bool = True,
               progress: bool = True, force: bool = False, lang: str | None = None,
               lexicon: str | Path | None = None, glosses: list[str] | None = None,
               jobs: int | None = None) -> BuildReport:
    """Build (or bring up to date) the site in `site` from the gallery folder `src`.

    `lang` ("el" or "en") is the language of every page; None: Greek on the
    index and the sign-language pages, English on the others (i18n.page_language).
    `lexicon` adds one page per sign of a notation lexicon (only `glosses`, when given):
    the "dicta" category (lexicon_entries.py). `jobs` processes compile the changed entries
    (None: one per usable core; 1: in this process); the files are written here, in entry
    order, so any `jobs` gives the same bytes (parallel.py)."""
    entries = load_manifests(list(manifests) if manifests else manifest_files(Path(src)))
    if lexicon is not None:
        from .lexicon_entries import lexicon_entries

        entries += lexicon_entries(lexicon, glosses)
    site = Path(site)
    site.mkdir(parents=True, exist_ok=True)
    report = BuildReport()
    state = rebuild.load_state(site)
    old = state.get("entries", {})
    writer = _Writer(site, report, state.get("made", {}))
    x3dom_js, x3dom_css = _install_x3dom(x3dom, writer)
    build_key = rebuild.build_key(x3dom_js, thumbnails_on, lang)
    _install_static(writer, build_key)
    metas, todo = {}, []
    # the last build's avatar name -> file, still right when nothing the lookup reads changed
    digests: dict = {("known", name): Path(path) for name, path in state.get("avatars", {}).items()
                     if state.get("build_key") == build_key}
    for entry in entries:
        if avatars and entry.scene is None:  # a cast's avatars are its scene file's
            entry.avatars = list(avatars)
        key = rebuild.entry_key(entry, build_key, digests)
        previous = old.get(entry.id)
        if not force and previous and previous["key"] == key and all((site / p).is_file() for p in previous["outputs"]):
            metas[entry.id] = previous
            report.skipped.append(entry.id)
            if not previous["ok"]:  # still broken: say so again, without recompiling
                report.failed[entry.id] = previous["error"]
                print(previous["error"], file=sys.stderr)
        else:
            metas[entry.id] = None  # keeps the index in entry order
            todo.append((entry, key, page_language(entry.category, lang)))
    queued = []
    if todo:
        queued = _compile_changed(site, todo, (x3dom_js, x3dom_css), jobs, writer, metas, report, progress)
    _thumbnails(site, queued, metas, writer, report, thumbnails_on, progress, (x3dom_js, x3dom_css))
    _remove_stale(site, old, metas)
    index_key = hashlib.sha256(json.dumps([build_key, [metas[e.id] for e in entries]], sort_keys=True)
                               .encode()).hexdigest()
    writer.derived("index.html", index_key, lambda: _index_html(entries, metas, page_language(None, lang)))
    avatars = {k[1]: str(v) for k, v in digests.items()
               if isinstance(k, tuple) and k[0] == "avatar" and v is not None}
    writer.write(STATE_FILE, json.dumps({"version": STATE_VERSION, "build_key": build_key, "entries": metas,
                                         "made": writer.made, "avatars": avatars},
                                        indent=1, sort_keys=True) + "\n")
    return report


def _compile_changed(site: Path, todo: list, x3dom_urls, jobs: int | None, writer: _Writer, metas: dict,
                     report: BuildReport, progress: bool) -> list[str]:
    """Compile `todo` and write its files; the ids of the entries that built (their stills are due)."""
    from tqdm import tqdm

    queued = []
    results = _compile_all(todo, _compiler.Workshop(site / "entries" / "_"), x3dom_urls, jobs)
    with tqdm(total=len(todo), desc="gallery", unit="entry", file=sys.stderr,
              disable=not progress or not todo, leave=False) as bar:
        for meta, files in results:
            for rel, data in files:
                writer.write(rel, data)
            metas[meta["id"]] = meta
            if meta["ok"]:
                report.built.append(meta["id"])
                queued.append(meta["id"])
            else:
                report.failed[meta["id"]] = meta["error"]
                bar.write(meta["error"], file=sys.stderr)
            bar.update(1)
    return queued


def _compile_all(todo: list, shop: Workshop | None, x3dom_urls, jobs: int | None):
    """(meta, files) of each (entry, key, lang) of `todo`, in order, from `jobs` worker processes."""
    def crashed(job, exc: BaseException):
        entry, key, _ = job
        return _meta(entry, key, error=internal_error(entry, exc, "compiling (its worker process died)")), []

    return parallel.ordered_map(lambda job: build_entry(job[0], job[1], shop, x3dom_urls, job[2]), todo,
                                parallel.default_jobs() if jobs is None else jobs, crashed)


class _Collector:
    """Stands in for the site writer in a compile: keeps (site-relative path, bytes) in write order."""

    def __init__(self) -> None:
        self.files: list[tuple[str, bytes]] = []

    def write(self, rel: str, data: str | bytes) -> None:
        self.files.append((rel, data.encode("utf-8") if isinstance(data, str) else data))


def build_entry(entry: Entry, key: str, shop: Workshop, x3dom_urls, lang: str) -> tuple[dict, list]:
    """One entry compiled and its pages rendered: (its state-file meta, [(site-relative path, bytes)]).

    Never raises for the entry's own faults: a broken entry comes back with ok=False and its
    diagnostic in meta["error"] and no files."""
    meta = _meta(entry, key)
    try:
        if entry.problem is not None:
            raise StepError(entry.problem)
        compiled = [shop.compile(entry, a) for a in entry.avatars]
    except StepError as err:
        meta["error"] = "\n".join(format_diagnostic(d) for d in err.diagnostics)
    except Exception as exc:  # noqa: BLE001 - a compiler bug in one entry must not sink the site
        meta["error"] = internal_error(entry, exc, "compiling")
    if meta["error"] is not None:
        return meta, []
    labels = [c.avatar for c in compiled]
    folder = f"entries/{entry.id}"
    out = _Collector()
    for item in compiled:
        meta["outputs"] += _write_entry_files(entry, item, labels, folder, out, x3dom_urls, lang)
    duration = compiled[0].animation.duration
    meta.update(ok=True, duration=round(duration, 3), length=round(duration * entry.repeat, 3),
                avatars=labels, href=f"{folder}/{labels[0]}.html", thumbnail=None,
                thumbnail_note="thumbnail not taken (--no-thumbnails)")
    return meta, out.files


def _meta(entry: Entry, key: str, error: str | None = None) -> dict:
    """An entry's state-file record before its compile (a failed one when `error` is given)."""
    return {"key": key, "id": entry.id, "title": entry.title, "category": entry.category,
            "repeat": entry.repeat, "ok": False, "error": error, "outputs": [],
            "search": search_key(" ".join((entry.title, entry.greek, entry.english, entry.handshape)))}


def internal_error(entry: Entry, exc: BaseException, doing: str) -> str:
    """The compiler-style line for a bug (or a dead worker) met while `doing` one entry."""
    return f"{entry.span}: error: internal error while {doing}: {type(exc).__name__}: {exc}"


_GZIP = GzipSizes()  # per worker process: each avatar's files start alike from entry to entry


def _write_entry_files(entry: Entry, item: Compiled, labels: list[str], folder: str, writer: _Writer,
                       x3dom_urls, lang: str) -> list[str]:
    """Downloads, plot and page of one avatar's compile; returns their site-relative paths."""
    written, downloads = [], []
    for fmt, text in item.files.items():
        name = f"{entry.id}-{item.avatar}.{fmt}"
        data = text if isinstance(text, bytes) else text.encode("utf-8")
        figures = plots.SizeFigures(item.animation.duration, len(data), _GZIP.size(f"{item.avatar}.{fmt}", data))
        writer.write(f"{folder}/{name}", data)
        written.append(f"{folder}/{name}")
        downloads.append({"name": name, "href": name, "bytes": figures.bytes,
                          "gzip_bytes": figures.gzip_bytes, "kbps": figures.kbps, "figures": figures})
    plot = f"angles-{item.avatar}.svg"
    writer.write(f"{folder}/{plot}", plots.angle_plot(item.animation, entry.title))
    written.append(f"{folder}/{plot}")
    wrl = downloads[0]["figures"]
    video = wrl.video_bytes()
    added = animation_part(item.files["wrl"], "wrl").encode("utf-8")
    anim = plots.SizeFigures(item.animation.duration, len(added), len(gzip.compress(added, 9, mtime=0)))
    captions = [{"start": round(c.start, 3), "end": round(c.end, 3), "text": c.text}
                for c in item.animation.captions]
    t = catalogue(lang)
    video_text = t.video_or.join(t.video_as.format(b=b, label=t.plot.videos.get(label, label))
                                 for label, b in sorted(video.items()))
    description, made_by = _description_parts(entry.description)
    html = pages.render(
        "gallery_entry.html.j2", lang, root="../../", title=entry.title, description=description,
        made_by=made_by, certainty=entry.certainty, category=entry.category,
        category_heading=t.categories.get(entry.category, entry.category),
        source_words=source_words(entry, t), credit=entry.credit or None,
        hamnosys=entry.notation.notation if entry.notation is not None else None,
        credit_detail=(f"{entry.credit}: {entry.notation.id} ({entry.raw.get('lexicon')})"
                       if entry.notation is not None else None),
        avatar=item.avatar, avatars=[{"name": a, "href": f"{a}.html"} for a in labels],
        x3dom_js=_from_entry(x3dom_urls[0]), x3dom_css=_from_entry(x3dom_urls[1]),
        timer=item.timer,
        duration=item.animation.duration, repeat=entry.repeat, joints=item.joints,
        scene_fragment=item.fragment, viewpoints=item.viewpoints, downloads=downloads,
        video_text=video_text, ratio=min(video.values()) / max(wrl.gzip_bytes, 1),
        animation_only=anim, animation_ratio=min(video.values()) / max(anim.gzip_bytes, 1),
        captions_json=json.dumps(captions, ensure_ascii=False),
        bitrate_svg=plots.bitrate_figure(wrl, ".wrl", animation=anim, words=t.plot), plot=plot,
        source_name=_source_name(entry), source_html=pages.highlight_step(item.source),
        warnings=[format_diagnostic(w) for w in item.warnings])
    writer.write(f"{folder}/{item.avatar}.html", html)
    written.append(f"{folder}/{item.avatar}.html")
    return written


def _description_parts(description: str) -> tuple[str, str | None]:
    """(what a viewer reads, the command it was made with): "made by: CMD; rest" puts CMD aside."""
    if not description.startswith("made by:"):
        return description, None
    command, _, rest = description[len("made by:"):].partition(";")
    return rest.strip(), command.strip()


# The words a viewer reads about where a sign comes from (the author's certainty labels map onto them).
_CERTAINTY_WORDS = {"verified": "source_verified", "partial": "source_partial", "unverified": "source_own",
                    "mixed": "source_mixed", "dicta": "source_dicta"}


def source_words(entry: Entry, t) -> str | None:
    """Where the entry's sign comes from, in words a viewer understands (None for body movements)."""
    if entry.category == "fingerspelling":
        return t.source_letter.format(c=entry.certainty or "?")
    if entry.category == "handshapes":
        return t.source_engineering
    key = _CERTAINTY_WORDS.get(entry.certainty or "")
    return t[key] if key else None


def _source_name(entry: Entry) -> str:
    if entry.kind == "notation":
        return f"the STEP script realised from the notation of {entry.notation.id} on this avatar"
    name = Path(entry.script).name
    return f"the STEP program step2vrml sign made from {name}" if entry.kind == "sign" else name


def _from_entry(url: str) -> str:
    """A site-relative URL as seen from entries/<id>/ (absolute URLs unchanged)."""
    return url if "//" in url else f"../../{url}"


def _thumbnails(site: Path, queued: list[str], metas: dict, writer: _Writer, report: BuildReport,
                enabled: bool, progress: bool, x3dom_urls: tuple[str, str]) -> None:
    if not enabled or not queued:
        return
    from tqdm import tqdm

    with tqdm(total=len(queued), desc="stills", unit="page", file=sys.stderr, disable=not progress,
              leave=False) as bar:
        stills = thumbnails.take_stills(site, [metas[i]["href"] for i in queued], thumbnails.THUMB_SIZE,
                                        lambda: bar.update(1), x3dom_urls)
    for entry_id in queued:
        meta, still = metas[entry_id], stills[metas[entry_id]["href"]]
        if isinstance(still, bytes):
            rel = f"entries/{entry_id}/thumb.png"
            writer.write(rel, still)
            meta.update(thumbnail=rel, thumbnail_note=None)
            meta["outputs"].append(rel)
        else:
            meta.update(thumbnail=None, thumbnail_note=still)
            report.thumbnail_notes[entry_id] = still


def _index_html(entries: list[Entry], metas: dict, lang: str) -> str:
    t = catalogue(lang)
    groups = []
    for key in CATEGORIES:
        members = [metas[e.id] for e in entries if metas[e.id]["category"] == key]
        if members:
            groups.append({"key": key, "heading": t.categories.get(key, key), "entries": members})
    unknown = [metas[e.id] for e in entries if metas[e.id]["category"] not in CATEGORIES]
    if unknown:
        groups.append({"key": "unsorted", "heading": t.categories.unsorted, "entries": unknown})
    failed = sum(1 for m in metas.values() if not m["ok"])
    index = [{"id": m["id"], "category": m["category"], "search": m.get("search", search_key(m["title"]))}
             for m in metas.values()]
    # inline, so the search needs no request (and works from file://); '</' cannot close the script
    search_json = json.dumps(index, ensure_ascii=False, separators=(",", ":")).replace("</", "<\\/")
    return pages.render("gallery_index.html.j2", lang, root="", categories=groups, entries=entries,
                        failed=failed, search_json=search_json,
                        thumb_width=thumbnails.THUMB_SIZE[0], thumb_height=thumbnails.THUMB_SIZE[1])


def _install_static(writer: _Writer, build_key: str) -> None:
    static = data_dir("templates") / "static"
    for name in STATIC_FILES:
        writer.write(f"static/{name}", (static / name).read_bytes())
    writer.derived("static/pygments.css", build_key, lambda: pages.pygments_css())


def _install_x3dom(x3dom: str | None, writer: _Writer) -> tuple[str, str]:
    """Copy X3DOM into SITE/x3dom/ (from a folder) or link it (a URL); the two URLs pages use."""
    if x3dom is not None and "//" in x3dom:  # every URL form has it; a folder needs no emitter import
        from ..emit.x3dom import is_url, player_urls

        if is_url(x3dom):
            return player_urls(x3dom)
    folder = Path(x3dom) if x3dom else default_x3dom_dir()
    if folder is None:
        raise fail("no X3DOM found: node_modules/x3dom is missing",
                   hint="run `npm install x3dom`, or give --x3dom DIR (the npm package's folder) or --x3dom URL")
    missing = [n for n in X3DOM_FILES if not (folder / n).is_file()]
    if missing:
        raise fail(f"--x3dom '{x3dom}': no {' or '.join(missing)} in that folder",
                   hint="give the folder of the x3dom npm package (node_modules/x3dom) or a URL")
    for name in X3DOM_FILES:
        writer.write(f"x3dom/{name}", (folder / name).read_bytes())
    return "x3dom/x3dom.js", "x3dom/x3dom.css"


def _remove_stale(site: Path, old: dict, metas: dict) -> None:
    """Delete files an earlier build made that this build no longer produces."""
    keep = {p for m in metas.values() for p in m["outputs"]}
    for entry_id, meta in old.items():
        for rel in meta.get("outputs", []):
            if rel not in keep and rel.startswith("entries/"):
                (site / rel).unlink(missing_ok=True)
        folder = site / "entries" / entry_id
        if entry_id not in metas and folder.is_dir() and not any(folder.iterdir()):
            shutil.rmtree(folder, ignore_errors=True)


__all__ = ["BuildReport", "build_site", "avatar_label", "default_x3dom_dir"]
