"""Where cached work lives: one root, one sub-folder per kind.

The root is ``$LOGNAV_CACHE`` if set, else ``<repo>/.cache`` (git-ignored). Every cache key holds
the content it was made from (and the core library's source, :func:`lognav.provenance.code_digest`),
so deleting the folder only costs time.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
KINDS = ("recordings", "maps", "encoders/crops", "encoders/towers", "paper")
"""The sub-folders: exploration recordings, map bundles, image-tower crops, towers trained by
benchmarks (the zero-shot ablation's), ``lognav paper`` keys."""


def cache_root(root=None) -> Path:
    """The cache root: ``root`` if given, else ``$LOGNAV_CACHE``, else ``<repo>/.cache``."""
    if root is not None:
        return Path(root)
    return Path(os.environ.get("LOGNAV_CACHE", REPO_ROOT / ".cache"))


def cache_dir(kind: str, root=None) -> Path:
    """The folder of one kind of cached work under :func:`cache_root` (not created here)."""
    if kind not in KINDS:
        raise ValueError(f"unknown cache kind {kind!r}; one of {', '.join(KINDS)}")
    return cache_root(root) / kind


@contextmanager
def exclusive(lock_path):
    """Hold an exclusive lock on the file ``lock_path`` (created) while the block runs, so two
    processes that make the same cached item (two benchmarks sharing a cache) take turns instead
    of writing one folder at once. The lock is ``flock``'s: it goes with the process that holds
    it, however that process ends."""
    import fcntl

    lock_path = Path(lock_path)
    lock_path.parent.mkdir(parents=True, exist_ok=True)
    with open(lock_path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)
