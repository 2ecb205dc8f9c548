"""The client as a package, as a user gets it: pip-installed into a fresh virtual environment (offline:
--no-index --no-build-isolation), then the README's ten-line example run by that environment's Python
against a daemon, from a directory where only the installed copy can be imported, and mypy --strict
on the example against the installed package (which it reads only if py.typed was installed).

The environment is made from Debian's python3 (/usr/bin/python3, with python3-venv, python3-setuptools
and python3-wheel: scripts/dev installs them), the interpreter python3-envmapd-client targets;
ENVMAP_VENV_PYTHON picks another. The source is copied first, so that the build's egg-info and build/
never land in the work tree.
"""

from __future__ import annotations

import os
import pathlib
import re
import shutil
import subprocess
import sys
from typing import Iterator

import pytest

import envmapd_client as ec

HERE = pathlib.Path(__file__).resolve().parent
PACKAGE_SOURCE = HERE.parent
README = HERE.parents[2] / "README.md"


def venv_python() -> str:
    chosen = os.environ.get("ENVMAP_VENV_PYTHON")
    if chosen:
        return chosen
    return "/usr/bin/python3" if os.access("/usr/bin/python3", os.X_OK) else sys.executable


def readme_example() -> str:
    text = README.read_text(encoding="utf-8")
    m = re.search(r"<!-- example: python-ten-lines -->\s*```python\n(.*?)```", text, re.S)
    assert m, "README.md has no python-ten-lines example"
    return m.group(1)


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Iterator[pathlib.Path]:
    """The virtual environment's python, with the package installed from a copy of client/python."""
    root = tmp_path_factory.mktemp("pkg")
    source = root / "src"
    shutil.copytree(PACKAGE_SOURCE, source, ignore=shutil.ignore_patterns("tests", "__pycache__", "*.egg-info", "build"))
    venv = root / "venv"
    subprocess.run([venv_python(), "-m", "venv", "--system-site-packages", str(venv)], check=True)
    python = venv / "bin" / "python"
    r = subprocess.run([str(python), "-m", "pip", "install", "--no-index", "--no-build-isolation", "--no-deps",
                        "--disable-pip-version-check", str(source)], capture_output=True, text=True)
    assert r.returncode == 0, "pip install failed:\n" + r.stdout[-2000:] + r.stderr[-2000:]
    yield python


def test_the_installed_package_is_typed_and_is_the_one_imported(installed: pathlib.Path, tmp_path: pathlib.Path) -> None:
    r = subprocess.run([str(installed), "-c", "import envmapd_client, sys; print(envmapd_client.__file__)"],
                       cwd=tmp_path, capture_output=True, text=True, check=True)
    module = pathlib.Path(r.stdout.strip())
    assert module.is_relative_to(installed.parent.parent), f"imported {module}, not the virtual environment's copy"
    assert (module.parent / "py.typed").is_file(), "py.typed was not installed"
    assert (module.parent / "_wire_schema.json").is_file(), "_wire_schema.json (package data) was not installed"


def test_the_readme_example_saves_a_frame_and_an_atlas(installed: pathlib.Path, daemon: str,
                                                       tmp_path: pathlib.Path) -> None:
    script = tmp_path / "example.py"
    script.write_text(readme_example(), encoding="utf-8")
    # The example connects to the default socket: $XDG_RUNTIME_DIR/envmapd.sock is the test daemon's.
    assert os.path.basename(daemon) == "envmapd.sock"
    env = dict(os.environ, XDG_RUNTIME_DIR=os.path.dirname(daemon))
    env.pop("PYTHONPATH", None)
    r = subprocess.run([str(installed), str(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr[-3000:]
    frame = (tmp_path / "frame.png").read_bytes()
    atlas = (tmp_path / "atlas.png").read_bytes()
    assert ec.png_size(frame) == (640, 480)
    assert ec.png_size(atlas) == (3 * 68, 2 * 68)  # the test daemon's faces of 64, gutter 2


def test_mypy_strict_accepts_the_example_against_the_installed_package(installed: pathlib.Path,
                                                                        tmp_path: pathlib.Path) -> None:
    mypy = shutil.which("mypy")
    if mypy is None:
        pytest.skip("mypy is not installed (Debian: mypy; scripts/dev installs it)")
    script = tmp_path / "example.py"
    script.write_text(readme_example(), encoding="utf-8")
    # --python-executable: resolve imports in the virtual environment, where only py.typed makes the
    # package's annotations visible (without it mypy reports a missing library stub or marker).
    r = subprocess.run([mypy, "--strict", "--no-incremental", "--python-executable", str(installed), str(script)],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    # And a mistake in a call is found: the annotations are really read.
    script.write_text("import envmapd_client as ec\nec.Render(width='wide')\n", encoding="utf-8")
    r = subprocess.run([mypy, "--strict", "--no-incremental", "--python-executable", str(installed), str(script)],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode != 0 and "width" in r.stdout, r.stdout + r.stderr


def test_the_package_itself_passes_mypy_strict() -> None:
    mypy = shutil.which("mypy")
    if mypy is None:
        pytest.skip("mypy is not installed (Debian: mypy; scripts/dev installs it)")
    r = subprocess.run([mypy, "--strict", "--no-incremental", str(PACKAGE_SOURCE / "envmapd_client")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
