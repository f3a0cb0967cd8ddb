"""The data folders (hanim_models, templates, gallery, stdlib) are found from a checkout and from an installed wheel."""

from __future__ import annotations

import subprocess
import sys
import zipfile

import pytest

from conftest import ROOT
from step2vrml.resources import data_dir

CHECK = (
    "import sys; from step2vrml.resources import data_dir, PACKAGE_DIR;"
    "from step2vrml.avatar.loader import load_avatar;"
    "from step2vrml.step.library import stdlib_programs;"
    "assert str(PACKAGE_DIR).startswith(sys.argv[1]), PACKAGE_DIR;"
    "h = load_avatar('default')[1][0];"
    "print(len(h.joints), len(stdlib_programs()), (data_dir('templates') / 'x3dom_page.html.j2').is_file(),"
    " (data_dir('gallery') / 'body' / 'walk.step').is_file())"
)


@pytest.mark.parametrize("folder", ["hanim_models", "templates", "gallery"])
def test_checkout_finds_data(folder):
    assert data_dir(folder) == ROOT / folder


@pytest.mark.slow
def test_installed_wheel_finds_data(tmp_path):
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                    "-w", str(wheels), str(ROOT)], check=True)
    (wheel,) = wheels.glob("step2vrml-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "step2vrml/_data/hanim_models/default.wrl" in names
    assert "step2vrml/stdlib/gsl/alphabet.step" in names
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target),
                    str(wheel)], check=True)
    # run from an empty folder so neither the checkout nor the editable install is on the path first
    out = subprocess.run([sys.executable, "-I", "-c", f"import sys; sys.path.insert(0, {str(target)!r}); " + CHECK,
                          str(target)], capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    joints, programs, template, gallery = out.stdout.split()
    assert int(joints) == 79 and int(programs) >= 9
    assert template == "True" and gallery == "True"
