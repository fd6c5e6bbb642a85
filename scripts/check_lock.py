#!/usr/bin/env python3
"""scripts/check_lock.py -- prove that environment.lock installs on every supported machine.

    .venv/bin/python scripts/check_lock.py                 # both machines, table on stdout
    .venv/bin/python scripts/check_lock.py --json out.json # plus the table as JSON

The project runs on Debian 12 (glibc 2.36), CPython 3.11, on x86_64 and aarch64. For each machine
this evaluates the lock's environment markers as that machine would, then asks the package index
(PEP 691 JSON, ``$PIP_INDEX_URL`` or PyPI) and pip's local ``find-links`` folders whether a wheel
of the pinned version exists whose tags that machine accepts (``packaging.tags``, the rules pip
uses). Nothing is downloaded; no second machine is needed.

A pin with no such wheel but a source archive is a *source build*: allowed only where
``SOURCE_BUILDS`` lists it (llama-cpp-python everywhere, pybullet on aarch64; cached by pip), so a new
surprise build fails the check. A pin with neither fails it.

Exit status: 0 all resolve, 1 something does not, 3 the index cannot be reached (the caller
skips with the message printed).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import urllib.error
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from packaging.markers import default_environment
from packaging.requirements import Requirement
from packaging.specifiers import SpecifierSet
from packaging.tags import compatible_tags, cpython_tags
from packaging.utils import canonicalize_name, parse_sdist_filename, parse_wheel_filename

REPO = Path(__file__).resolve().parent.parent
LOCK = REPO / "environment.lock"

MACHINES = ("x86_64", "aarch64")
"""``uname -m`` of every machine the project supports."""
GLIBC_MINOR = 36
"""Debian 12's glibc is 2.36: wheels tagged manylinux_2_x with x <= 36 install."""
PYTHON = (3, 11)

SOURCE_BUILDS = {
    ("pybullet", "aarch64"): "no aarch64 wheel on PyPI; pip builds it from the sdist (~4 min on 2 cores) "
                             "and keeps the wheel in its cache (`pip cache dir`/wheels)",
    ("llama-cpp-python", "x86_64"): "no wheel on PyPI; pip builds it from the sdist (~5 min on 2 cores, "
                                    "CMAKE_ARGS from scripts/bootstrap.sh) and caches the wheel",
    ("llama-cpp-python", "aarch64"): "no wheel on PyPI; pip builds it from the sdist (CMAKE_ARGS from "
                                     "scripts/bootstrap.sh) and caches the wheel",
}
"""(package, machine) pairs known to build from source, with why."""


def machine_tags(machine: str) -> set:
    """Every wheel tag CPython 3.11 on Debian 12 / ``machine`` accepts (most specific first)."""
    platforms = [f"manylinux_2_{m}_{machine}" for m in range(GLIBC_MINOR, 16, -1)]
    platforms += [f"manylinux2014_{machine}", f"linux_{machine}"]
    if machine == "x86_64":
        platforms += ["manylinux2010_x86_64", "manylinux1_x86_64"]
    tags = set(cpython_tags(PYTHON, abis=["cp311", "abi3", "none"], platforms=platforms))
    tags |= set(compatible_tags(PYTHON, interpreter="cp311", platforms=platforms))
    return tags


def machine_environment(machine: str) -> dict:
    """Marker environment of CPython 3.11 on Linux ``machine`` (PEP 508 names)."""
    env = default_environment()
    env.update(platform_machine=machine, sys_platform="linux", platform_system="Linux", os_name="posix",
               python_version="3.11", implementation_name="cpython", platform_python_implementation="CPython")
    env["python_full_version"] = "3.11.0"
    return env


def read_lock(path: Path = LOCK) -> list[Requirement]:
    """The lock's pins, one :class:`Requirement` each (comments and blank lines skipped)."""
    pins = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        req = Requirement(line)
        spec = list(req.specifier)
        if len(spec) != 1 or spec[0].operator != "==":
            raise SystemExit(f"check_lock: {path.name}:{n}: {line!r} is not an exact '==' pin")
        pins.append(req)
    return pins


def index_url() -> str:
    return os.environ.get("PIP_INDEX_URL", "https://pypi.org/simple").rstrip("/")


def find_links_dirs() -> list[Path]:
    """Local wheel folders pip is told about (``PIP_FIND_LINKS``, this machine's pip config)."""
    raw = os.environ.get("PIP_FIND_LINKS", "")
    return [Path(p) for p in raw.split() if Path(p).is_dir()]


def index_files(name: str, timeout: float = 30) -> list[str]:
    """File names the index and the local find-links folders hold for project ``name``."""
    req = urllib.request.Request(f"{index_url()}/{canonicalize_name(name)}/",
                                 headers={"Accept": "application/vnd.pypi.simple.v1+json"})
    try:
        with urllib.request.urlopen(req, timeout=timeout) as resp:
            files = [f["filename"] for f in json.load(resp)["files"] if not f.get("yanked")]
    except urllib.error.HTTPError as exc:
        if exc.code == 404:
            files = []
        else:
            raise
    for folder in find_links_dirs():
        files += [p.name for p in folder.iterdir()]
    return files


def _matches(filename: str, name: str, spec: SpecifierSet):
    """('wheel', tags) or ('sdist', None) when ``filename`` is ``name`` at a version ``spec`` admits."""
    try:
        if filename.endswith(".whl"):
            fname, version, _, tags = parse_wheel_filename(filename)
            kind = "wheel"
        elif filename.endswith((".tar.gz", ".zip")):
            fname, version = parse_sdist_filename(filename)
            tags, kind = None, "sdist"
        else:
            return None
    except Exception:  # odd names in a find-links folder are not ours to judge
        return None
    if fname != canonicalize_name(name) or not spec.contains(version, prereleases=True):
        return None
    return kind, tags


def check(pins: list[Requirement], machines=MACHINES, workers: int = 16) -> list[dict]:
    """One row per (pin, machine): how that machine gets it (wheel file, source build, missing)."""
    with ThreadPoolExecutor(workers) as pool:
        listings = dict(zip([p.name for p in pins], pool.map(index_files, [p.name for p in pins])))
    rows = []
    for machine in machines:
        env, accepted = machine_environment(machine), machine_tags(machine)
        for pin in pins:
            if pin.marker is not None and not pin.marker.evaluate(env):
                continue
            wheels, sdists = [], []
            for filename in listings[pin.name]:
                hit = _matches(filename, pin.name, pin.specifier)
                if hit and hit[0] == "wheel" and hit[1] & accepted:
                    wheels.append(filename)
                elif hit and hit[0] == "sdist":
                    sdists.append(filename)
            key = (canonicalize_name(pin.name), machine)
            if wheels:
                status, detail = "wheel", sorted(wheels)[0]
            elif sdists and key in SOURCE_BUILDS:
                status, detail = "source build (expected)", SOURCE_BUILDS[key]
            elif sdists:
                status, detail = "UNEXPECTED source build", sorted(sdists)[0]
            else:
                status, detail = "MISSING", f"no file of {pin.name}{pin.specifier} for {machine}"
            rows.append({"machine": machine, "package": pin.name, "version": str(pin.specifier)[2:],
                         "status": status, "detail": detail})
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--lock", type=Path, default=LOCK)
    parser.add_argument("--json", type=Path, default=None, help="also write the rows as JSON here")
    args = parser.parse_args(argv)
    pins = read_lock(args.lock)
    try:
        rows = check(pins)
    except (urllib.error.URLError, TimeoutError, OSError) as exc:
        print(f"check_lock: SKIP: the package index {index_url()} cannot be reached ({exc}); "
              "the lock's platforms were not checked", file=sys.stderr)
        return 3
    bad = [r for r in rows if r["status"] not in ("wheel", "source build (expected)")]
    for machine in MACHINES:
        mine = [r for r in rows if r["machine"] == machine]
        builds = [r for r in mine if r["status"].startswith("source")]
        print(f"{machine}: {len(mine)} pins, {len(mine) - len(builds)} wheels, "
              f"{len(builds)} source builds ({', '.join(r['package'] for r in builds) or 'none'})")
    for r in bad:
        print(f"  {r['machine']}: {r['package']}=={r['version']}: {r['status']}: {r['detail']}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    print("check_lock: OK, the lock installs on " + " and ".join(MACHINES) if not bad
          else f"check_lock: FAILED, {len(bad)} pins do not install")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
