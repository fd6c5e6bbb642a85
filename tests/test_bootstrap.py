"""scripts/bootstrap.sh refuses an unsupported machine or Python at once, with one clear sentence."""

import os
import stat
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _fake(tmp_path, name: str, body: str) -> None:
    path = tmp_path / name
    path.write_text("#!/bin/sh\n" + body + "\n")
    path.chmod(path.stat().st_mode | stat.S_IEXEC)


def _bootstrap(tmp_path, **env):
    return subprocess.run(["bash", str(REPO / "scripts" / "bootstrap.sh")], capture_output=True, text=True, timeout=60,
                          env={**os.environ, "PATH": f"{tmp_path}:{os.environ['PATH']}",
                               "VENV": str(tmp_path / "venv"), **env})


def test_an_unsupported_machine_stops_at_once(tmp_path):
    _fake(tmp_path, "uname", 'if [ "$1" = -m ]; then echo riscv64; else /bin/uname "$@"; fi')
    out = _bootstrap(tmp_path)
    assert out.returncode == 1
    assert "this machine is 'riscv64'; lognav supports Debian 12 on x86_64 or aarch64 only" in out.stderr
    assert not (tmp_path / "venv").exists()


def test_another_python_stops_at_once(tmp_path):
    _fake(tmp_path, "python3.12", 'echo 3.12')
    out = _bootstrap(tmp_path, PYTHON=str(tmp_path / "python3.12"))
    assert out.returncode == 1
    assert "is Python 3.12; lognav needs 3.11" in out.stderr and "Set PYTHON=" in out.stderr
    assert not (tmp_path / "venv").exists()


def test_help_describes_the_machines():
    out = subprocess.run(["bash", str(REPO / "scripts" / "bootstrap.sh"), "--help"], capture_output=True, text=True,
                         timeout=30)
    assert out.returncode == 0 and "aarch64" in out.stdout and "libgfortran5" in out.stdout


def test_a_missing_system_library_without_root_prints_the_apt_command(tmp_path):
    _fake(tmp_path, "ldconfig", "exit 0")  # no library known to the loader
    _fake(tmp_path, "id", 'if [ "$1" = -u ]; then echo 1000; else /usr/bin/id "$@"; fi')
    _fake(tmp_path, "sudo", "exit 1")  # no passwordless sudo
    out = _bootstrap(tmp_path)
    assert out.returncode == 1
    assert "missing Debian packages: libusb-1.0-0" in out.stderr
    assert "apt-get update && apt-get install -y --no-install-recommends libusb-1.0-0" in out.stderr
    if os.uname().machine == "aarch64":
        assert "libgfortran5" in out.stderr
    assert not (tmp_path / "venv").exists()
