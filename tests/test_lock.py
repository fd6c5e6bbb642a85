"""environment.lock serves both machines (x86_64 and aarch64) and agrees with pyproject.toml."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "scripts"))
import check_lock  # noqa: E402


def _lock_for(machine: str) -> dict:
    env = check_lock.machine_environment(machine)
    return {canonicalize_name(r.name): r for r in check_lock.read_lock()
            if r.marker is None or r.marker.evaluate(env)}


@pytest.mark.parametrize("machine", check_lock.MACHINES)
def test_open3d_by_machine(machine):
    pins = _lock_for(machine)
    want = {"x86_64": ("open3d-cpu", "0.19.0"), "aarch64": ("open3d", "0.20.0")}[machine]
    assert str(pins[want[0]].specifier) == f"=={want[1]}"
    assert sum(name.startswith("open3d") for name in pins) == 1, "exactly one open3d build per machine"
    assert str(pins["torch"].specifier) == "==2.13.0" and "torchvision" not in pins


@pytest.mark.parametrize("machine", check_lock.MACHINES)
def test_pyproject_dependencies_are_locked(machine):
    env = check_lock.machine_environment(machine)
    deps = [Requirement(d) for d in tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["dependencies"]]
    pins = _lock_for(machine)
    for dep in deps:
        if dep.marker is not None and not dep.marker.evaluate(env):
            continue
        name = canonicalize_name(dep.name)
        assert name in pins, f"pyproject dependency {dep} has no pin in environment.lock for {machine}"
        version = str(pins[name].specifier)[2:]
        assert dep.specifier.contains(version, prereleases=True), f"{dep} vs lock {version}"


def test_every_pin_installs_on_both_machines():
    """Asks the package index; no second machine and no download needed."""
    out = subprocess.run([sys.executable, str(REPO / "scripts" / "check_lock.py")], capture_output=True,
                         text=True, timeout=300)
    if out.returncode == 3:
        pytest.skip(out.stderr.strip())
    assert out.returncode == 0, out.stdout + out.stderr
    assert "source builds (llama_cpp_python)\naarch64" in out.stdout
    assert "source builds (llama_cpp_python, pybullet)" in out.stdout


def test_a_pin_missing_on_one_machine_fails_the_check(tmp_path):
    lock = tmp_path / "bad.lock"
    lock.write_text("open3d-cpu==0.19.0\nnumpy==2.4.6\n")  # open3d-cpu has no aarch64 wheel
    out = subprocess.run([sys.executable, str(REPO / "scripts" / "check_lock.py"), "--lock", str(lock)],
                         capture_output=True, text=True, timeout=120)
    if out.returncode == 3:
        pytest.skip(out.stderr.strip())
    assert out.returncode == 1
    assert "aarch64: open3d-cpu==0.19.0: MISSING" in out.stdout


def test_machine_tags_accept_debian_12_wheels_only():
    tags = {str(t) for t in check_lock.machine_tags("aarch64")}
    assert "cp311-cp311-manylinux_2_35_aarch64" in tags and "py3-none-any" in tags
    assert "cp311-cp311-manylinux_2_38_aarch64" not in tags  # newer glibc than Debian 12's 2.36
    assert not any("x86_64" in t for t in tags)
