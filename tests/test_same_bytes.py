"""Every gallery entry compiled with numpy's full SIMD dispatch and again with the dispatched features disabled: identical bytes.

numpy picks SIMD kernels for the machine it runs on (`__cpu_dispatch__`), and
their last bits may differ from the baseline kernels. The compiler's float
decisions (keyframe reduction above all) must not flip on such differences,
so a fresh clone on another machine writes the same files as the goldens.
Each mode is one subprocess that compiles every manifest entry onto the
default avatar and prints a SHA-256 per entry; the two listings must agree.
"""

from __future__ import annotations

import os
import subprocess
import sys

from conftest import ROOT

_COMPILE_ALL = r"""
import hashlib, sys
from pathlib import Path
from step2vrml.emit import EmitOptions, emit
from step2vrml.gallery.compiler import KINDS, Workshop
from step2vrml.gallery.manifest import load_manifests, manifest_files

try:
    from numpy._core import _multiarray_umath as umath
except ImportError:  # numpy 1.x
    from numpy.core import _multiarray_umath as umath
print("dispatch", *[f for f in umath.__cpu_dispatch__ if umath.__cpu_features__.get(f)])
shop = Workshop()
scene, humanoid = shop.avatar("default")
options = EmitOptions(loop=True, start="load", title="same bytes")
for entry in load_manifests(manifest_files(Path(sys.argv[1]))):
    if entry.problem is not None:
        print(entry.id, "problem", entry.problem.message)
        continue
    animation, _ = KINDS[entry.kind](shop, entry, humanoid)
    text = emit("wrl", scene, humanoid, [animation], options, [])
    print(entry.id, hashlib.sha256(text.encode("utf-8")).hexdigest())
"""


def _dispatched_features() -> list[str]:
    """The SIMD dispatch targets numpy uses on this CPU (beyond its compiled-in baseline)."""
    try:
        from numpy._core import _multiarray_umath as umath
    except ImportError:  # numpy 1.x
        from numpy.core import _multiarray_umath as umath
    return [f for f in umath.__cpu_dispatch__ if umath.__cpu_features__.get(f)]


def _start(extra_env: dict[str, str]) -> subprocess.Popen:
    env = {**os.environ, **extra_env}
    env.pop("NPY_ENABLE_CPU_FEATURES", None)
    return subprocess.Popen([sys.executable, "-c", _COMPILE_ALL, str(ROOT / "gallery")], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _hashes(proc: subprocess.Popen) -> list[str]:
    out, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err[-3000:]
    return out.splitlines()


def test_gallery_compiles_to_the_same_bytes_without_simd_dispatch():
    # Both modes run at once (one per core). With no dispatch target on this CPU the two runs
    # are alike and the test still checks that two processes write the same bytes.
    full = _start({"NPY_DISABLE_CPU_FEATURES": ""})
    reduced = _start({"NPY_DISABLE_CPU_FEATURES": " ".join(_dispatched_features())})
    full_hashes, reduced_hashes = _hashes(full), _hashes(reduced)
    assert full_hashes[0] == " ".join(["dispatch", *_dispatched_features()])
    assert reduced_hashes[0] == "dispatch"  # the variable took effect: no dispatch target left
    assert len(full_hashes) > 50 and not any(" problem " in line for line in full_hashes)
    assert reduced_hashes[1:] == full_hashes[1:]
