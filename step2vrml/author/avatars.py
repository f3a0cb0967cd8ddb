"""An avatar name (shipped, or a file path on the server) in; the loaded avatar, its joint menu and its X3DOM rest scene out.

Only shipped avatars and files under the folders the server was started
with (`--allow-path`, the folder of `-a FILE`) are read: a page (or another
site's script) cannot make the server read /etc/passwd. Each load runs in a
budgeted worker process (`worker.py`).

The joint menu follows the original platform (thesis ch. 5): the 16 body
joints of H-Anim LOA 1 (LOA 1 without HumanoidRoot), then the 30 finger
joints (thumb1-3 and index/middle/ring/pinky 1-3 of each hand), then every
other joint of the avatar in document order; each by its script name (the
H-Anim 1.1 name, which scripts use for 1.1 and 2.0 avatars alike). Each joint
also carries its reset group, the same split the `pose_reset`/`finger_reset`
primitives make: "finger" (actions.is_finger), "face" (below skullbase, which
neither reset touches) or "body".
"""

from __future__ import annotations

import re
import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path

from .. import actions
from ..avatar.loader import shipped_avatars
from ..avatar.model import Humanoid, Joint
from ..avatar.scene import Scene
from ..diagnostics import Diagnostic, did_you_mean, fail, warning
from ..emit.common import id_part
from ..emit.x3dom import x3dom_scene_fragment
from ..motion.tracks import Animation

BODY_JOINTS = ("skullbase", "vc4", "vl5", "sacroiliac",
               "l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow", "r_wrist",
               "l_hip", "l_knee", "l_ankle", "r_hip", "r_knee", "r_ankle")
FINGER_JOINTS = tuple(f"{side}_{finger}{i}" for side in ("l", "r")
                      for finger in ("thumb", "index", "middle", "ring", "pinky") for i in (1, 2, 3))
REST_CLIP = "rest"  # name of the empty clip the rest scene is emitted with
CACHE_SIZE = 8  # avatars kept loaded (shipped ones and files), least recently used dropped first
_VIEWPOINT = re.compile(r"<Viewpoint DEF='([^']+)'(?: description='([^']*)')?")


@dataclass(frozen=True)
class JointEntry:
    """One row of the page's joint menu."""

    name: str  # script name (H-Anim 1.1 canonical name)
    def_name: str  # DEF (and element id) of the joint's Transform in the X3DOM scene
    menu: str  # "body" (the 16), "finger" (the 30) or "other"
    reset: str  # "body", "finger" or "face": which reset button returns it to rest


@dataclass
class LoadedAvatar:
    """A loaded avatar and what the page needs about it."""

    key: str  # what the page names it by: a shipped name, or the file path as typed
    scene: Scene
    humanoid: Humanoid
    joints: list[JointEntry]
    fragment: str  # the X3DOM <Scene> at rest (an empty clip), for the page to show
    viewpoints: list[tuple[str, str]]  # (DEF, description), in document order
    notes: list[Diagnostic] = field(default_factory=list)  # e.g. "several humanoids: using the first"


def shipped_names() -> list[str]:
    """The shipped avatars, the default first."""
    names = list(shipped_avatars())
    return sorted(names, key=lambda n: (n != "default", n))


def joint_def(joint: Joint) -> str:
    """The DEF the emitters give a joint's Transform (the file's own DEF, else hanim_<name>)."""
    return joint.def_name or f"hanim_{id_part(joint.name)}"


def _reset_groups(humanoid: Humanoid) -> dict[str, str]:
    skull = humanoid.joint("skullbase")
    face: set[str] = set()
    stack = list(skull.children) if skull is not None else []
    while stack:
        name = stack.pop()
        face.add(name)
        stack.extend(humanoid.joints[name].children)
    return {name: ("finger" if actions.is_finger(j) else "face" if name in face else "body")
            for name, j in humanoid.joints.items()}


def joint_menu(humanoid: Humanoid, fragment: str) -> list[JointEntry]:
    """The menu rows for every joint whose Transform the fragment holds, in menu order."""
    groups = _reset_groups(humanoid)
    rows: list[JointEntry] = []
    seen: set[str] = set()

    def add(joint: Joint | None, menu: str) -> None:
        if joint is None or joint.name in seen:
            return
        seen.add(joint.name)
        def_name = joint_def(joint)
        if f"DEF='{def_name}'" in fragment:
            rows.append(JointEntry(joint.canonical, def_name, menu, groups[joint.name]))

    for name in BODY_JOINTS:
        add(humanoid.joint(name), "body")
    for name in FINGER_JOINTS:
        add(humanoid.joint(name), "finger")
    for joint in humanoid.joints.values():
        add(joint, "other")
    return rows


def load(key: str) -> LoadedAvatar:
    """Load an avatar (shipped name or path) and build its menu and rest scene; StepError when it cannot be."""
    from ..avatar.loader import load_avatar as load_standalone_avatar

    if not key.strip():
        raise fail("no avatar given: pick a shipped one or type the path of a .wrl/.x3d/.x3dv file")
    scene, humanoids = load_standalone_avatar(key)
    humanoid = humanoids[0]
    notes = []
    if len(humanoids) > 1:
        notes.append(warning(f"the avatar has {len(humanoids)} humanoids; the page uses the first, "
                             f"'{humanoid.name}'"))
    fragment = x3dom_scene_fragment(scene, humanoid, [Animation(1.0, {}, name=REST_CLIP)])
    viewpoints = [(d, desc or d) for d, desc in _VIEWPOINT.findall(fragment)]
    return LoadedAvatar(key, scene, humanoid, joint_menu(humanoid, fragment), fragment, viewpoints, notes)


def load_confined(key: str, folders: tuple[Path, ...]) -> LoadedAvatar:
    """`load`, with the avatar's urls allowed to reach the server's folders too."""
    from ..avatar.inline import allowed_paths

    shipped = shipped_avatars()
    with allowed_paths(folders):
        if key not in shipped:
            return load(key)
        loaded = load(str(shipped[key]))  # the shipped file, even if the working folder has a file so named
    loaded.key = key
    return loaded


class AvatarCache:
    """Loaded avatars by key, least recently used dropped beyond CACHE_SIZE; a file is re-read when it changes."""

    def __init__(self, size: int = CACHE_SIZE, folders=(), budget=None) -> None:
        from .worker import Budget

        self._size = size
        self._items: OrderedDict[tuple[str, float | None], LoadedAvatar] = OrderedDict()
        self._lock = threading.Lock()
        self.folders = tuple(Path(f).resolve() for f in folders)  # where avatar files may be read
        self.budget = budget or Budget()
        self.spares = None  # spares.Spares the calls go to (see use_spares), else a child forked per call

    def use_spares(self, pool) -> None:
        """Send `run` calls to `pool`'s pre-forked children, passing the loaded avatars by reference."""
        with self._lock:
            self.spares = pool
            loaded = list(self._items.values())
        for avatar in loaded:
            pool.share(avatar)

    def run(self, fn, *args):
        """fn(*args) in a budgeted child (worker.run's contract), a spare when the cache has them."""
        from . import worker

        if self.spares is not None:
            return self.spares.run(fn, *args, budget=self.budget)
        return worker.run(fn, *args, budget=self.budget)

    def allow(self, folder: Path) -> None:
        self.folders += (Path(folder).resolve(),)

    def check(self, key: str) -> None:
        """A StepError unless `key` is a shipped avatar or a file under the allowed folders."""
        if key in shipped_avatars() or not key.strip():
            return
        try:
            real = Path(key).resolve()
        except (OSError, RuntimeError, ValueError):
            real = None
        if real is None or not any(real.is_relative_to(f) for f in self.folders):
            where = ", ".join(str(f) for f in self.folders) or "none"
            names = ", ".join(shipped_avatars())
            raise fail(f"avatar '{key}' is not one this server may read{did_you_mean(key, shipped_avatars())}",
                       hint=f"shipped avatars: {names}; files under the folders given with --allow-path "
                            f"or -a (now: {where})")

    def get(self, key: str) -> LoadedAvatar:
        from . import worker

        self.check(key)
        stamp = _stamp(key)
        with self._lock:
            cached = self._items.get((key, stamp))
            if cached is not None:
                self._items.move_to_end((key, stamp))
                return cached
        # Outside the lock: a slow (hostile) avatar must not hold up requests for the loaded ones.
        loaded = worker.run(load_confined, key, self.folders, budget=self.budget)
        with self._lock:
            self._items[(key, stamp)] = loaded
            while len(self._items) > self._size:
                self._items.popitem(last=False)
            pool = self.spares
        if pool is not None:
            pool.share(loaded)  # before any call passes it: the spares forked from now on hold it
        return loaded


def _stamp(key: str) -> float | None:
    """The file's modification time (None for a shipped name or a missing file)."""
    try:
        path = Path(key)
        return path.stat().st_mtime if path.is_file() else None
    except (OSError, ValueError):
        return None
