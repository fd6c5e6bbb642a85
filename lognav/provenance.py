"""Provenance of every result file: git commit, machine, config, seeds, durations."""

from __future__ import annotations

import datetime
import functools
import hashlib
import json
import os
import platform
import subprocess
from pathlib import Path

from .io.atomic import atomic_write_text

REPO_ROOT = Path(__file__).resolve().parent.parent


def git_commit() -> str:
    """The repository's HEAD commit (``-dirty`` if tracked code has changes), or 'unknown'.

    Changes under ``paper_results/`` do not count: a run rewrites them as it goes, and they are
    what the code produced, not the code.
    """
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO_ROOT, capture_output=True, text=True,
                                timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".", ":(exclude)paper_results"], cwd=REPO_ROOT,
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return (commit + ("-dirty" if dirty else "")) if commit else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


_COMMIT_AT_START = git_commit()
"""The commit when this process loaded lognav: the code a long run actually ran."""


_CORE_EXCLUDED = ("bench", "viz", "cli.py", "paper.py", "agent", "eval")
_NAVIGATION_MODULES = ("planning",)
"""Subpackages above the scene memory: only their ``grid.py`` (frontier planning) shapes a recording."""


@functools.lru_cache(maxsize=None)
def code_digest() -> str:
    """sha256 of the source that makes recordings, maps and crops.

    That is the library without the layers above the scene memory (``agent/``, ``eval/``, the
    navigation modules of ``planning/`` (its ``grid.py`` plans exploration and stays in),
    ``bench/``, ``viz/``, the CLI and ``paper.py``). Cached recordings and maps put it in their
    keys, so a change to the code that produced them rebuilds them instead of silently reusing
    what older code made, while work on navigation reuses them.
    """
    h = hashlib.sha256()
    root = REPO_ROOT / "lognav"
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        if rel.parts[0] in _CORE_EXCLUDED or "__pycache__" in rel.parts:
            continue
        if rel.parts[0] in _NAVIGATION_MODULES and rel.name != "grid.py":
            continue
        h.update(rel.as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def machine() -> dict:
    """What ran it: CPU count, platform, Python and key library versions."""
    info = {"architecture": platform.machine(), "platform": platform.platform(), "python": platform.python_version(), "cpus": os.cpu_count(),
            "processor": platform.processor()}
    for mod in ("numpy", "open3d", "torch", "pybullet", "trimesh"):
        try:
            info[mod] = __import__(mod).__version__
        except Exception:  # version probing must never fail a run
            pass
    return info


def provenance(config: dict | None = None, seeds=None, durations: dict | None = None) -> dict:
    """A provenance record to store beside a result.

    ``git_commit`` is the commit when the process started (the code that ran); when the tree has
    changed by the time the result is written, ``git_commit_at_write`` says so.
    """
    now = git_commit()
    extra = {} if now == _COMMIT_AT_START else {"git_commit_at_write": now}
    return {
        "git_commit": _COMMIT_AT_START,
        **extra,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": machine(),
        "config": config or {},
        "seeds": seeds,
        "durations_s": durations or {},
    }


def write_json(path, payload: dict) -> Path:
    """Write a JSON result atomically."""
    atomic_write_text(Path(path), json.dumps(payload, indent=1, sort_keys=False, default=str))
    return Path(path)
