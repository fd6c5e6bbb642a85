"""Screenshots of HTML pages (the static meshcat views) in headless Chromium.

Chromium renders WebGL in software (SwiftShader), so this works on a machine without a GPU or a
display. It is run with networking features off and a fresh profile, and reads the page from disk.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

import numpy as np

CHROMIUM_CANDIDATES = ("/usr/bin/chromium", "chromium", "chromium-browser", "google-chrome")


class ChromiumNotFoundError(RuntimeError):
    """No Chromium executable on this machine."""


def find_chromium() -> str:
    """Path of the Chromium executable (``$LOGNAV_CHROMIUM`` first, then the usual names).

    Raises
    ------
    ChromiumNotFoundError
        With the command that installs it.
    """
    env = os.environ.get("LOGNAV_CHROMIUM")
    for name in ((env,) if env else ()) + CHROMIUM_CANDIDATES:
        found = shutil.which(name)
        if found:
            return found
    raise ChromiumNotFoundError(
        "headless Chromium is needed to screenshot HTML pages but none was found "
        f"(tried {', '.join(CHROMIUM_CANDIDATES)}); install it with "
        "`apt-get install -y --no-install-recommends chromium` or set LOGNAV_CHROMIUM to its path"
    )


def chromium_command(url: str, png_path, width: int, height: int, user_data_dir,
                     virtual_time_ms: int = 8000, executable: str | None = None) -> list[str]:
    """The Chromium command line that screenshots ``url`` into ``png_path``."""
    return [
        executable or find_chromium(),
        "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
        "--disable-quic", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run", "--hide-scrollbars",
        f"--user-data-dir={user_data_dir}",
        f"--virtual-time-budget={int(virtual_time_ms)}",
        f"--window-size={int(width)},{int(height)}",
        f"--screenshot={png_path}",
        url,
    ]


def screenshot_html(html_path, png_path, width: int = 1024, height: int = 768, timeout: float = 60,
                    virtual_time_ms: int = 8000) -> Path:
    """Render a local HTML file in headless Chromium and save a PNG screenshot.

    Parameters
    ----------
    html_path : str or Path
        The page (e.g. :func:`lognav.viz.save_static_html` output).
    png_path : str or Path
        Where the screenshot goes (replaced if it exists).
    width, height : int [px]
        Window size.
    timeout : float [s]
        Wall-clock limit; Chromium (and its child processes) are killed past it.
    virtual_time_ms : int
        Chromium's virtual time budget: how long the page may run its scripts before the shot [ms].

    Returns
    -------
    pathlib.Path
        ``png_path``.

    Raises
    ------
    ChromiumNotFoundError
        Chromium is not installed.
    FileNotFoundError
        ``html_path`` does not exist.
    RuntimeError
        Chromium failed, timed out or wrote no screenshot (its output is in the message).
    """
    html_path = Path(html_path).resolve()
    if not html_path.is_file():
        raise FileNotFoundError(f"no HTML page at {html_path}")
    return screenshot_url(html_path.as_uri(), png_path, width, height, timeout, virtual_time_ms)


def screenshot_url(url: str, png_path, width: int = 1024, height: int = 768, timeout: float = 60,
                   virtual_time_ms: int = 8000) -> Path:
    """Load ``url`` (a ``file://`` page or a loopback server) in headless Chromium; save a PNG.

    Parameters and errors as :func:`screenshot_html`.
    """
    png_path = Path(png_path).resolve()
    png_path.parent.mkdir(parents=True, exist_ok=True)
    exe = find_chromium()
    profile = tempfile.mkdtemp(prefix="lognav-chromium-")
    tmp_png = png_path.with_name(f".{png_path.name}.{os.getpid()}.tmp.png")
    cmd = chromium_command(url, tmp_png, width, height, profile, virtual_time_ms, exe)
    try:
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                start_new_session=True)
        try:
            out, _ = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)  # its own session: Chromium and its helpers only
            proc.communicate()
            raise RuntimeError(f"chromium did not finish a screenshot of {url} within {timeout} s") from None
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        log = out.decode("utf-8", "replace")[-2000:]
        if proc.returncode != 0 or not tmp_png.is_file() or tmp_png.stat().st_size == 0:
            raise RuntimeError(f"chromium (exit code {proc.returncode}) wrote no screenshot of {url}:\n{log}")
        os.replace(tmp_png, png_path)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
        if tmp_png.exists():
            tmp_png.unlink()
    return png_path


def image_stats(png_path) -> dict:
    """Simple statistics of an image file: ``n_colors`` (distinct RGB values), ``std`` (of all
    channels, 0-255), ``size`` ((width, height) [px]) and ``background_fraction`` (share of pixels
    equal to the most common colour)."""
    from PIL import Image

    with Image.open(png_path) as im:
        rgb = np.asarray(im.convert("RGB"))
    flat = rgb.reshape(-1, 3).astype(np.int64)
    codes = (flat[:, 0] << 16) | (flat[:, 1] << 8) | flat[:, 2]
    values, counts = np.unique(codes, return_counts=True)
    return {
        "n_colors": int(len(values)),
        "std": float(rgb.std()),
        "size": (int(rgb.shape[1]), int(rgb.shape[0])),
        "background_fraction": float(counts.max() / counts.sum()),
    }


def is_blank(png_path, min_colors: int = 16, min_std: float = 2.0) -> bool:
    """Whether a screenshot shows (next to) nothing.

    Parameters
    ----------
    png_path : str or Path
    min_colors : int
        Fewer distinct colours than this counts as blank.
    min_std : float
        A pixel standard deviation (0-255 scale) below this counts as blank.

    Returns
    -------
    bool
    """
    stats = image_stats(png_path)
    return stats["n_colors"] < min_colors or stats["std"] < min_std
