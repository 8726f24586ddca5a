"""The grammar is found from a built wheel installed into a fresh venv, not only from the source tree."""
import os
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_wheel_install_checks_a_program(tmp_path):
    pytest.importorskip("build")
    dist = tmp_path / "dist"
    r = subprocess.run([sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(dist), str(ROOT)],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    wheel = next(dist.glob("tal-*.whl"))
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    py = env_dir / "bin" / "python"
    # dependencies come from this interpreter's site-packages; the project itself only from the wheel
    site = Path(sysconfig.get_paths()["purelib"])
    target_site = Path(subprocess.check_output([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                               text=True).strip())
    (target_site / "deps.pth").write_text(str(site) + "\n")
    r = subprocess.run([py, "-m", "pip", "install", "--no-deps", "--no-index", "-q", str(wheel)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([env_dir / "bin" / "tal", "check", str(ROOT / "programs" / "demo.tal")], capture_output=True,
                       text=True, cwd=work, env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    where = subprocess.check_output([py, "-c", "import tal.parser, tal; print(tal.__file__)"], text=True, cwd=work, env=env)
    assert str(env_dir) in where          # really the installed copy, not the source tree
