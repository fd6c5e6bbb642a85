"""Posed RGB-D recordings on disk: the format exploration writes and mapping reads.

Folder layout (one recording)::

    recording/
      meta.json          {"format": "lognav-recording", "version": 1, "width", "height",
                          "intrinsics": 3x3 K [px], "depth_scale": 1000.0, "depth_range": [0.5, 5.0],
                          "frame": "world z up, metres; camera OpenCV (x right, y down, z forward)",
                          "scene": optional scene name, "n_frames"}
      poses.jsonl        one JSON object per frame: {"index", "rgb", "depth", "world_T_cam": 4x4, "t": s}
      rgb/000000.png     8-bit RGB
      depth/000000.png   16-bit depth in millimetres (depth_scale units per metre), 0 = invalid
      masks/000000.png   optional, 16-bit class-agnostic instance masks (0 = none): a segmenter's
                         output (in simulation the renderer's instance ids stand in for one; the
                         categories are never stored, they come from the image tower)

``world_T_cam`` maps camera-frame points to the world frame; depth is the z coordinate in the
camera frame. A real robot's recording converted to this layout is mapped exactly like a
simulated one (:func:`read_recording`). Frames are appended one by one (``poses.jsonl`` is only
extended after the images exist), so an interrupted recording stays readable.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import LognavError
from .atomic import atomic_write_bytes, atomic_write_text

FORMAT = "lognav-recording"
VERSION = 1


class RecordingError(LognavError, ValueError):
    """A recording folder that does not follow the format; the message says what is wrong."""


@dataclass
class Frame:
    """One posed RGB-D frame.

    Attributes
    ----------
    rgb : (h, w, 3) uint8
    depth : (h, w) float32 [m], 0 = invalid
    world_T_cam : (4, 4) float
    t : float [s], time stamp
    masks : (h, w) int32 or None
        Class-agnostic instance masks (0 = no instance).
    """

    rgb: np.ndarray
    depth: np.ndarray
    world_T_cam: np.ndarray
    t: float = 0.0
    masks: np.ndarray | None = None


def _png_bytes(array: np.ndarray) -> bytes:
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(array).save(buf, format="PNG")
    return buf.getvalue()


class RecordingWriter:
    """Writes frames into a recording folder.

    Parameters
    ----------
    folder : path
    intrinsics : (3, 3) float [px]
    width, height : int [px]
    depth_range : (float, float) [m]
    scene : str, optional
    """

    def __init__(self, folder, intrinsics, width: int, height: int, depth_range=(0.5, 5.0), scene: str | None = None):
        self.folder = Path(folder)
        (self.folder / "rgb").mkdir(parents=True, exist_ok=True)
        (self.folder / "depth").mkdir(parents=True, exist_ok=True)
        (self.folder / "masks").mkdir(parents=True, exist_ok=True)
        self.meta = {"format": FORMAT, "version": VERSION, "width": int(width), "height": int(height),
                     "intrinsics": np.asarray(intrinsics, float).tolist(), "depth_scale": 1000.0,
                     "depth_range": list(map(float, depth_range)),
                     "frame": "world z up, metres; camera OpenCV (x right, y down, z forward)",
                     "scene": scene, "n_frames": 0}
        self._poses = self.folder / "poses.jsonl"
        self._poses.write_text("")
        atomic_write_text(self.folder / "meta.json", json.dumps(self.meta, indent=1))

    def add(self, frame: Frame) -> int:
        """Append a frame; returns its index."""
        i = self.meta["n_frames"]
        name = f"{i:06d}.png"
        depth_mm = np.clip(np.round(frame.depth * self.meta["depth_scale"]), 0, 65535).astype(np.uint16)
        atomic_write_bytes(self.folder / "rgb" / name, _png_bytes(frame.rgb))
        atomic_write_bytes(self.folder / "depth" / name, _png_bytes(depth_mm))
        record = {"index": i, "rgb": f"rgb/{name}", "depth": f"depth/{name}",
                  "world_T_cam": np.asarray(frame.world_T_cam, float).round(6).tolist(), "t": float(frame.t)}
        if frame.masks is not None:
            if frame.masks.max(initial=0) > 65535:
                raise RecordingError("instance mask ids must fit in 16 bits")
            atomic_write_bytes(self.folder / "masks" / name, _png_bytes(frame.masks.astype(np.uint16)))
            record["masks"] = f"masks/{name}"
        with self._poses.open("a") as f:
            f.write(json.dumps(record) + "\n")
        self.meta["n_frames"] = i + 1
        return i

    def close(self) -> Path:
        """Write the final frame count."""
        atomic_write_text(self.folder / "meta.json", json.dumps(self.meta, indent=1))
        return self.folder


class Recording:
    """A recording folder opened for reading (frames are loaded lazily).

    Attributes
    ----------
    intrinsics : (3, 3) float [px]
    width, height : int
    depth_range : (float, float) [m]
    poses : (n, 4, 4) float, ``world_T_cam`` per frame
    """

    def __init__(self, folder):
        self.folder = Path(folder)
        meta_path = self.folder / "meta.json"
        if not meta_path.exists():
            raise RecordingError(f"{self.folder}: no meta.json; is this a lognav recording folder? (see lognav.io.recording)")
        try:
            self.meta = json.loads(meta_path.read_text())
        except json.JSONDecodeError as exc:
            raise RecordingError(f"{meta_path}: not valid JSON ({exc})") from exc
        if self.meta.get("format") != FORMAT:
            raise RecordingError(f"{meta_path}: field 'format' must be {FORMAT!r}")
        if self.meta.get("version") != VERSION:
            raise RecordingError(f"{meta_path}: field 'version' is {self.meta.get('version')!r}, this lognav reads {VERSION}")
        for key in ("width", "height", "intrinsics", "depth_scale"):
            if key not in self.meta:
                raise RecordingError(f"{meta_path}: missing field {key!r}")
        self.intrinsics = np.asarray(self.meta["intrinsics"], float)
        if self.intrinsics.shape != (3, 3):
            raise RecordingError(f"{meta_path}: field 'intrinsics' must be a 3x3 matrix")
        self.width, self.height = int(self.meta["width"]), int(self.meta["height"])
        self.depth_range = tuple(self.meta.get("depth_range", (0.1, 10.0)))
        self.entries = []
        poses_path = self.folder / "poses.jsonl"
        if not poses_path.exists():
            raise RecordingError(f"{self.folder}: no poses.jsonl")
        for n, line in enumerate(poses_path.read_text().splitlines()):
            if not line.strip():
                continue
            try:
                entry = json.loads(line)
                pose = np.asarray(entry["world_T_cam"], float)
                entry["rgb"], entry["depth"]
            except (json.JSONDecodeError, KeyError, TypeError) as exc:
                raise RecordingError(f"{poses_path}: line {n + 1} is not a frame record ({exc})") from exc
            if pose.shape != (4, 4) or not np.allclose(pose[3], [0, 0, 0, 1]):
                raise RecordingError(f"{poses_path}: line {n + 1}: world_T_cam must be a 4x4 rigid transform")
            if "index" in entry and entry["index"] != len(self.entries):
                raise RecordingError(f"{poses_path}: line {n + 1} is frame {entry['index']!r}, expected "
                                     f"{len(self.entries)} (frames must be numbered 0, 1, 2... in order: a "
                                     "recording cut short at its start or written by two processes at once); "
                                     "record it again")
            self.entries.append(entry)
        n_meta = self.meta.get("n_frames")
        if n_meta is not None and int(n_meta) != len(self.entries):
            raise RecordingError(f"{meta_path}: field 'n_frames' is {n_meta} but {poses_path.name} holds "
                                 f"{len(self.entries)} frames (a recording that was interrupted before it closed, "
                                 "or changed since); record it again, or drop 'n_frames' to read it as it is")
        self.poses = np.array([e["world_T_cam"] for e in self.entries], float).reshape(-1, 4, 4)

    def __len__(self) -> int:
        return len(self.entries)

    def frame(self, i: int) -> Frame:
        """Load frame ``i`` (RGB uint8, depth in metres)."""
        from PIL import Image

        entry = self.entries[i]
        rgb_path, depth_path = self.folder / entry["rgb"], self.folder / entry["depth"]
        for p in (rgb_path, depth_path):
            if not p.exists():
                raise RecordingError(f"{self.folder}: frame {i} names {p.relative_to(self.folder)}, which is missing")
        rgb = np.asarray(Image.open(rgb_path).convert("RGB"))
        depth_raw = np.asarray(Image.open(depth_path))
        if depth_raw.dtype != np.uint16 and depth_raw.dtype != np.int32:
            raise RecordingError(f"{depth_path}: depth must be a 16-bit PNG in millimetres, got {depth_raw.dtype}")
        depth = depth_raw.astype(np.float32) / float(self.meta["depth_scale"])
        if rgb.shape[:2] != (self.height, self.width) or depth.shape != (self.height, self.width):
            raise RecordingError(f"{self.folder}: frame {i} is not {self.height}x{self.width} as meta.json says")
        masks = None
        if entry.get("masks"):
            mask_path = self.folder / entry["masks"]
            if not mask_path.exists():
                raise RecordingError(f"{self.folder}: frame {i} names {entry['masks']}, which is missing")
            masks = np.asarray(Image.open(mask_path)).astype(np.int32)
        return Frame(rgb, depth, self.poses[i], float(entry.get("t", 0.0)), masks)

    def __iter__(self):
        for i in range(len(self)):
            yield self.frame(i)


def read_recording(folder) -> Recording:
    """Open a recording folder (see the module docstring for the format)."""
    return Recording(folder)
