"""A .glb in, three.js (the npm package) playing it in headless Chromium out: GLTFLoader, an AnimationMixer, world rotations of named nodes at chosen times, screenshots.

    with three_stage() as stage:
        page = stage.three_page(stage.add(path_to_glb))
        page.world_quaternions(1.5, ["r_elbow"])   # [[w, x, y, z]]
        page.screenshot(Path("held.png"))
"""

from __future__ import annotations

import json
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from browserkit import LOAD_TIMEOUT_MS, ROOT, chromium, serve

THREE = ROOT / "node_modules" / "three"

PAGE = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>three.js</title><link rel="icon" href="data:,">
<style>html, body { margin: 0; background: #fff; } canvas { display: block; }</style>
<script type="importmap">{"imports": {"three": "./three/build/three.module.js",
                                      "three/addons/": "./three/examples/jsm/"}}</script>
</head><body>
<script type="module">
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
window.__three = { state: "loading" };
const params = new URLSearchParams(location.search);
const [w, h] = [Number(params.get("w")), Number(params.get("h"))];
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setSize(w, h);
document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xffffff);
scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(1, 3, 4);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(Number(params.get("fov")), w / h, 0.05, 50);
const eye = params.get("eye").split(",").map(Number), at = params.get("at").split(",").map(Number);
camera.position.set(...eye);
camera.lookAt(...at);
new GLTFLoader().load(params.get("src"), gltf => {
  scene.add(gltf.scene);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const action = mixer.clipAction(gltf.animations[0]);
  action.setLoop(THREE.LoopOnce);
  action.clampWhenFinished = true;
  action.play();
  const pose = t => { mixer.setTime(t); gltf.scene.updateMatrixWorld(true); renderer.render(scene, camera); };
  window.__three = {
    state: "loaded",
    duration: gltf.animations[0].duration,
    at(t, names) {
      pose(t);
      return names.map(n => { const q = new THREE.Quaternion();
                              gltf.scene.getObjectByName(n).getWorldQuaternion(q);
                              return [q.w, q.x, q.y, q.z]; });
    },
    pose,
  };
}, undefined, err => { window.__three = { state: "error", error: String(err) }; });
</script></body></html>
"""


@dataclass
class ThreePage:
    page: object  # playwright Page

    def world_quaternions(self, t: float, names: list[str]) -> list[list[float]]:
        """Each named node's world rotation (w x y z) with the clip at `t` seconds."""
        return self.page.evaluate("([t, names]) => window.__three.at(t, names)", [t, names])

    def screenshot(self, t: float, path: Path | None = None) -> bytes:
        self.page.evaluate("(t) => window.__three.pose(t)", t)
        data = self.page.locator("canvas").screenshot(type="png")
        if path is not None:
            Path(path).write_bytes(data)
        return data


@dataclass
class ThreeStage:
    folder: Path
    base_url: str
    browser: object
    width: int
    height: int

    def add(self, path: Path) -> str:
        target = self.folder / Path(path).name
        target.write_bytes(Path(path).read_bytes())
        return target.name

    def three_page(self, glb_url: str, *, eye=(0, 1.3, 3.2), at=(0, 1.0, 0), fov=35) -> ThreePage:
        query = (f"src={glb_url}&w={self.width}&h={self.height}&fov={fov}"
                 f"&eye={','.join(map(str, eye))}&at={','.join(map(str, at))}")
        page = self.browser.new_page()
        page.goto(f"{self.base_url}three.html?{query}")
        page.wait_for_function("window.__three && window.__three.state !== 'loading'",
                               timeout=LOAD_TIMEOUT_MS)
        state = page.evaluate("window.__three.state + ' ' + (window.__three.error || '')")
        if not state.startswith("loaded"):
            raise AssertionError(f"three.js could not load {glb_url}: {state}")
        return ThreePage(page)


@contextmanager
def three_stage(width: int = 480, height: int = 640) -> Iterator[ThreeStage]:
    with tempfile.TemporaryDirectory(prefix="threekit-") as tmp:
        folder = Path(tmp)
        (folder / "three").symlink_to(THREE.resolve())
        (folder / "three.html").write_text(PAGE, encoding="utf-8")
        with serve(folder) as url, chromium(width, height) as browser:
            yield ThreeStage(folder, url, browser, width, height)


def missing() -> str | None:
    from browserkit import missing_requirements

    if not (THREE / "build" / "three.module.js").is_file():
        return "node_modules/three is missing (npm ci)"
    return missing_requirements()


__all__ = ["ThreePage", "ThreeStage", "three_stage", "missing", "json"]
