"""The MJCF models are found from a clone (editable install) and from an installed wheel."""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import mujoco
import pytest

import prehension
from prehension.errors import ModelError
from prehension.paths import model_path, models_dir

REPO = Path(__file__).resolve().parents[1]
PACKAGE = Path(prehension.__file__).resolve().parent


def test_models_dir_from_this_checkout() -> None:
    found = models_dir()
    if PACKAGE == REPO / "src" / "prehension":  # a clone, editable install
        assert found == REPO / "models"
    else:  # an installed wheel
        assert found == PACKAGE / "models"
    for name in ("arm.xml", "scene.xml"):
        assert model_path(name) == found / name
        mujoco.MjModel.from_xml_path(str(model_path(name)))


def test_unknown_model_name_lists_the_valid_ones() -> None:
    with pytest.raises(
        ModelError, match=r"'nope.xml' not found; valid names: \[.*'arm.xml'.*'scene.xml'"
    ):
        model_path("nope.xml")


def _python(code: str, pythonpath: Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(pythonpath)
    return subprocess.run(
        [sys.executable, "-c", code],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def test_missing_models_raise_model_error(tmp_path: Path) -> None:
    """A package without its models (a broken install) says where it looked."""
    pkg = tmp_path / "site" / "prehension"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    for name in ("paths.py", "errors.py"):
        shutil.copy(PACKAGE / name, pkg / name)
    code = (
        "import prehension.paths as p\n"
        "try:\n    p.models_dir()\n"
        "except p.ModelError as e:\n    print('ModelError', e)\n"
    )
    out = _python(code, tmp_path / "site", tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("ModelError cannot find the MJCF models")
    assert str(pkg / "models") in out.stdout


def _build_wheel(dest: Path) -> Path:
    """Build the project's wheel into ``dest``.

    Without build isolation when hatchling (the build backend) is installed, so no network
    is needed; otherwise pip fetches the backend from the package index.
    """
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dest)]
    if importlib.util.find_spec("hatchling") is not None:
        cmd.append("--no-build-isolation")
    out = subprocess.run(
        [*cmd, str(REPO)], capture_output=True, text=True, timeout=300, check=False
    )
    assert out.returncode == 0, out.stdout + out.stderr
    wheels = sorted(dest.glob("prehension-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


@pytest.mark.skipif(
    not (REPO / "pyproject.toml").is_file(), reason="needs the source tree to build a wheel"
)
def test_models_found_from_an_installed_wheel(tmp_path: Path) -> None:
    wheel = _build_wheel(tmp_path / "dist")
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        for name in ("arm.xml", "scene.xml"):
            assert f"prehension/models/{name}" in names
            assert zf.read(f"prehension/models/{name}") == (REPO / "models" / name).read_bytes()
        assert "prehension/paths.py" in names
        site = tmp_path / "site"
        zf.extractall(site)
    code = (
        "import mujoco, prehension, prehension.paths as p\n"
        "print(prehension.__file__)\n"
        "print(p.models_dir())\n"
        "m = mujoco.MjModel.from_xml_path(str(p.model_path('scene.xml')))\n"
        "print(m.nu)\n"
    )
    out = _python(code, site, tmp_path)  # cwd outside the clone
    assert out.returncode == 0, out.stderr
    package_file, found, nu = out.stdout.split()
    assert Path(package_file).resolve().is_relative_to(site.resolve())
    assert Path(found).resolve() == (site / "prehension" / "models").resolve()
    assert int(nu) == 9
