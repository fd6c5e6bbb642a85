"""Instance crops rendered from houses: the image tower's training and evaluation data.

A *crop* is the square image region around one object instance's mask in a rendered frame, with
some context, resized to ``size x size`` pixels. :func:`crop_instance` is the one cropping rule,
used both here (training/evaluation data) and by the mapping code on live frames, so the tower
sees at run time what it was trained on.

Views are drawn per object: a navigable point ``min_distance..max_distance`` metres away (agent
height, any room: occluders and all), the camera turned towards the object with a random yaw
offset (so the object is not always centred) and a pitch either level (the agent's camera) or
aimed at the object's centre. Every instance visible with at least ``min_pixels`` pixels in such a
frame gives a crop, not only the aimed-at one, so one render yields several crops.

Captions follow Topo-Field's SBERT targets: ``"a {category}"`` and ``"a {category} in the {room}"``.

Houses are rendered once per configuration and cached under ``<cache root>/encoders/crops/`` (or
``$LOGNAV_CROP_CACHE``; one ``.npz`` per house, written atomically); the cache key is a hash of the :class:`CropConfig`
and :data:`CROP_VERSION`.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..categories import OBJECT_CATEGORIES, REGION_TYPES
from ..io.cache import cache_dir as cache_folder
from ..provenance import code_digest
from ..scenes.navigability import NavGrid
from ..scenes.generators import GENERATORS, generate
from ..sim.camera import AGENT_CAMERA_HEIGHT, Camera, CameraConfig, camera_pose
from ..sim.views import goal_view_pose

CROP_VERSION = 1
"""Bump when the rendering or cropping rule changes; invalidates the crop cache."""

HOUSE_ID_OFFSET = {"rows": 0, "homes": 1_000_000}
"""Added to a house's seed in :attr:`CropSet.house`, so that houses of two generators with one seed
stay apart (rows house 1000 is ``1000``, homes house 1000 is ``1001000``)."""


def house_uid(seed: int, generator: str = "rows") -> int:
    """The :attr:`CropSet.house` value of house ``seed`` of ``generator``."""
    return int(seed) + HOUSE_ID_OFFSET[generator]


def default_cache_dir() -> Path:
    """``$LOGNAV_CROP_CACHE`` if set, else ``encoders/crops`` under the cache root (:mod:`lognav.io.cache`)."""
    return Path(os.environ.get("LOGNAV_CROP_CACHE", cache_folder("encoders/crops")))


def caption(category: str, room_type: str | None = None) -> str:
    """The SBERT caption of an object: ``"a chair"`` or ``"a chair in the dining room"``."""
    return f"a {category}" if room_type is None else f"a {category} in the {room_type}"


def category_captions() -> list[str]:
    """``"a {category}"`` for every one of :data:`~lognav.categories.OBJECT_CATEGORIES`, in order."""
    return [caption(c) for c in OBJECT_CATEGORIES]


def room_captions() -> list[str]:
    """``"a {category} in the {room}"``, row-major over (category, room type)."""
    return [caption(c, r) for c in OBJECT_CATEGORIES for r in REGION_TYPES]


@dataclass(frozen=True)
class CropConfig:
    """How crops are rendered and cut out."""

    generator: str = "rows"
    """Procedural generator of the houses (:data:`lognav.scenes.generators.GENERATORS`)."""
    size: int = 64
    """Side of the square crop [px]."""
    render_width: int = 320
    """Width of the rendered frame the crops are cut from [px]."""
    render_height: int = 240
    """Height of the rendered frame [px]."""
    hfov_deg: float = 79.0
    """Horizontal field of view of the frame [deg] (the agent's camera)."""
    context: float = 0.15
    """Margin added on each side of the mask's bounding box, as a fraction of its longer side."""
    min_pixels: int = 300
    """Instances with fewer visible pixels in the frame give no crop."""
    views_per_object: int = 3
    """Aimed views rendered per object of the house."""
    min_distance: float = 0.7
    """Closest camera distance to the object's centre [m]."""
    max_distance: float = 3.5
    """Farthest camera distance to the object's centre [m]."""
    yaw_jitter_deg: float = 25.0
    """Largest offset of the camera heading from the object's bearing [deg]."""
    level_fraction: float = 0.5
    """Fraction of views with a level camera (pitch 0, as the agent's); the rest aim at the object."""
    tries_per_view: int = 6
    """Viewpoints tried per aimed view before giving up (the object may be occluded)."""
    all_visible: bool = True
    """Also crop every other instance visible in an aimed view."""
    min_in_frame: float = 0.6
    """Instances whose projected 3D box lies less than this fraction inside the frame give no crop
    (slivers at the image border are unrecognisable)."""
    min_fill: float = 0.12
    """Instances covering less than this fraction of the in-frame part of their projected box give
    no crop (mostly hidden behind a wall or another object)."""

    def key(self) -> str:
        """Short hash naming the cache folder of this configuration and of the code that renders it."""

        fields = asdict(self)
        if fields["generator"] == "rows":
            del fields["generator"]  # the key of the rows houses' crops is what it was before homes
        text = json.dumps({"version": CROP_VERSION, "code": code_digest(), **fields}, sort_keys=True)
        return hashlib.sha1(text.encode()).hexdigest()[:12]


@dataclass
class CropSet:
    """Crops of one or more houses, as parallel arrays.

    Attributes
    ----------
    images : (n, s, s, 3) uint8
    category : (n,) int
        Index into :data:`~lognav.categories.OBJECT_CATEGORIES`.
    room : (n,) int
        Index into :data:`~lognav.categories.REGION_TYPES` of the object's room (-1: unknown); the
        first seven are :data:`~lognav.categories.ROOM_TYPES`, as before the homes existed.
    instance : (n,) int
        Instance id within its house.
    house : (n,) int
        House: its seed plus :data:`HOUSE_ID_OFFSET` of its generator (:func:`house_uid`).
    view : (n,) int
        Index of the rendered frame within its house (crops of one frame share it).
    target : (n,) bool
        Whether the frame was aimed at this instance.
    pixels : (n,) int
        Visible mask pixels in the frame.
    distance : (n,) float
        Camera-to-object-centre distance, horizontal [m].
    in_frame : (n,) float
        Fraction of the object's projected 3D box inside the frame.
    fill : (n,) float
        Visible pixels / in-frame area of the projected box (low: occluded).
    """

    images: np.ndarray
    category: np.ndarray
    room: np.ndarray
    instance: np.ndarray
    house: np.ndarray
    view: np.ndarray
    target: np.ndarray
    pixels: np.ndarray
    distance: np.ndarray
    in_frame: np.ndarray
    fill: np.ndarray
    meta: dict = field(default_factory=dict)

    FIELDS = ("images", "category", "room", "instance", "house", "view", "target", "pixels", "distance",
              "in_frame", "fill")

    def __len__(self) -> int:
        return len(self.category)

    def subset(self, keep) -> "CropSet":
        """The crops selected by a boolean mask or index array."""
        return CropSet(*(getattr(self, f)[keep] for f in self.FIELDS), meta=dict(self.meta))

    @classmethod
    def concat(cls, sets: list["CropSet"], meta: dict | None = None) -> "CropSet":
        if not sets:
            raise ValueError("no crop sets to concatenate")
        return cls(*(np.concatenate([getattr(s, f) for s in sets]) for f in cls.FIELDS), meta=meta or {})

    @property
    def instance_key(self) -> np.ndarray:
        """(n,) int64: ``house * 100_000 + instance``, unique across houses."""
        return self.house.astype(np.int64) * 100_000 + self.instance

    @classmethod
    def empty(cls, size: int) -> "CropSet":
        z, f = np.zeros(0, np.int32), np.zeros(0, np.float32)
        return cls(np.zeros((0, size, size, 3), np.uint8), z, z, z, z, z, np.zeros(0, bool), z, f, f, f)


# -- the cropping rule -------------------------------------------------------------------------
def crop_box(mask: np.ndarray, context: float = 0.15) -> tuple[int, int, int, int] | None:
    """Square box around a mask: ``(row0, col0, side, side)`` [px], may reach outside the image.

    Parameters
    ----------
    mask : (h, w) bool
    context : float
        Margin on each side as a fraction of the bounding box's longer side.
    """
    rows = np.flatnonzero(mask.any(1))
    cols = np.flatnonzero(mask.any(0))
    if len(rows) == 0:
        return None
    r0, r1, c0, c1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    side = max(r1 - r0, c1 - c0) * (1.0 + 2.0 * context)
    rc, cc = (r0 + r1) / 2.0, (c0 + c1) / 2.0
    # same arithmetic as lognav.memory.observations.crop_around_mask: identical crops at run time
    top, left = int(round(rc - side / 2.0)), int(round(cc - side / 2.0))
    side = max(int(round(side)), 1)
    return top, left, side, side


def crop_instance(rgb: np.ndarray, mask: np.ndarray, size: int = 64, context: float = 0.15) -> np.ndarray | None:
    """Cut the square region around ``mask`` out of ``rgb`` and resize it.

    The square keeps the object's aspect ratio (shape is the cue; colour is not, see DESIGN.md);
    parts of the square outside the frame are black.

    Parameters
    ----------
    rgb : (h, w, 3) uint8
    mask : (h, w) bool
        The instance's pixels.
    size : int
        Output side [px].
    context : float
        See :func:`crop_box`.

    Returns
    -------
    (size, size, 3) uint8, or None if the mask is empty
    """
    from PIL import Image

    box = crop_box(mask, context)
    if box is None:
        return None
    r0, c0, side, _ = box
    h, w = mask.shape
    canvas = np.zeros((side, side, 3), np.uint8)
    rs, re = max(r0, 0), min(r0 + side, h)
    cs, ce = max(c0, 0), min(c0 + side, w)
    canvas[rs - r0:re - r0, cs - c0:ce - c0] = rgb[rs:re, cs:ce]
    # PIL's bilinear resize filters over the source footprint when shrinking (no aliasing)
    return np.asarray(Image.fromarray(canvas).resize((size, size), Image.BILINEAR))


def crops_of_observation(obs, size: int = 64, context: float = 0.15, min_pixels: int = 300,
                         instance_ids=None) -> dict[int, np.ndarray]:
    """Crops of every instance visible in a rendered frame.

    Parameters
    ----------
    obs : lognav.sim.camera.Observation
    size, context : see :func:`crop_instance`
    min_pixels : int
        Instances with fewer visible pixels are skipped.
    instance_ids : iterable of int, optional
        Only these instances.

    Returns
    -------
    dict
        ``instance_id -> (size, size, 3) uint8``.
    """
    ids, counts = np.unique(obs.instance, return_counts=True)
    out = {}
    wanted = None if instance_ids is None else set(int(i) for i in instance_ids)
    for iid, n in zip(ids, counts):
        if iid <= 0 or n < min_pixels or (wanted is not None and int(iid) not in wanted):
            continue
        out[int(iid)] = crop_instance(obs.rgb, obs.instance == iid, size, context)
    return out


# -- rendering houses ------------------------------------------------------------------------------
def box_visibility(obj, world_T_cam: np.ndarray, intrinsics: np.ndarray, width: int, height: int,
                   pixels: int) -> tuple[float, float]:
    """How much of an object a frame shows, from its 3D bounding box.

    Parameters
    ----------
    obj : SceneObject
    world_T_cam : (4, 4) float
    intrinsics : (3, 3) float [px]
    width, height : int
        Frame size [px].
    pixels : int
        The instance's visible mask pixels.

    Returns
    -------
    in_frame : float
        Fraction of the projected box's image rectangle inside the frame (0 if the box reaches
        behind the camera).
    fill : float
        ``pixels`` / in-frame area of that rectangle.
    """
    w, d, h = obj.size
    local = np.array([[sx * w / 2, sy * d / 2, z, 1.0] for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, h)])
    p_cam = (np.linalg.inv(world_T_cam) @ obj.world_T_obj @ local.T)[:3].T
    if np.any(p_cam[:, 2] < 0.1):
        return 0.0, 0.0
    uv = (p_cam @ intrinsics.T)[:, :2] / p_cam[:, 2:3]
    (u0, v0), (u1, v1) = uv.min(0), uv.max(0)
    area = max((u1 - u0) * (v1 - v0), 1e-6)
    inside = max(min(u1, width) - max(u0, 0.0), 0.0) * max(min(v1, height) - max(v0, 0.0), 0.0)
    return float(inside / area), float(pixels / max(inside, 1e-6))


def _visible_enough(obj, obs, cfg: CropConfig, scale: int = 1) -> bool:
    """Whether ``obs`` shows ``obj`` well enough to crop it (``scale``: pixel-count factor of a
    reduced-resolution frame)."""
    pixels = int((obs.instance == obj.instance_id).sum()) * scale
    if pixels < cfg.min_pixels:
        return False
    h, w = obs.instance.shape
    in_frame, fill = box_visibility(obj, obs.world_T_cam, obs.intrinsics, w, h, pixels / scale)
    return in_frame >= cfg.min_in_frame and fill >= cfg.min_fill


def _room_index(scene, obj) -> int:
    if obj.room_id is None:
        return -1
    try:
        return REGION_TYPES.index(scene.room(obj.room_id).room_type)
    except (KeyError, ValueError):
        return -1


def house_crops(seed: int, config: CropConfig | None = None, scene=None, grid=None) -> CropSet:
    """Render the crops of one procedural house.

    Parameters
    ----------
    seed : int
        House seed (of ``config.generator``, :func:`lognav.scenes.generators.generate`); also seeds
        the viewpoints, so the result is a pure function of ``seed`` and ``config``.
    config : CropConfig
    scene, grid : Scene, NavGrid, optional
        Reused if given (``scene`` must then be ``generate(seed, config.generator)``).

    Returns
    -------
    CropSet
    """
    cfg = config or CropConfig()
    if cfg.generator not in GENERATORS:
        raise ValueError(f"unknown house generator {cfg.generator!r}; expected one of {', '.join(GENERATORS)}")
    scene = scene if scene is not None else generate(seed, cfg.generator)
    grid = grid if grid is not None else NavGrid(scene)
    camera = Camera(scene, CameraConfig(width=cfg.render_width, height=cfg.render_height, hfov_deg=cfg.hfov_deg))
    rng = np.random.default_rng([int(seed), 7_919])  # 7919: salt, so viewpoints differ from episode draws
    xs, ys = grid.cell_centers()
    comp = grid.largest_component
    objects = {o.instance_id: o for o in scene.objects}
    rows = {k: [] for k in CropSet.FIELDS}
    n_views = 0
    for obj in scene.objects:
        d = np.hypot(xs - obj.position[0], ys - obj.position[1])
        cells = np.argwhere(comp & (d >= cfg.min_distance) & (d <= cfg.max_distance))
        if len(cells) == 0:
            continue
        for _ in range(cfg.views_per_object):
            for _try in range(cfg.tries_per_view):
                xy = grid.to_world(cells[rng.integers(len(cells))])[0]
                bearing = float(np.arctan2(obj.position[1] - xy[1], obj.position[0] - xy[0]))
                yaw = bearing + np.deg2rad(rng.uniform(-cfg.yaw_jitter_deg, cfg.yaw_jitter_deg))
                if rng.random() < cfg.level_fraction:
                    pitch = 0.0
                else:
                    target_z = obj.position[2] + obj.size[2] / 2
                    pitch = float(np.arctan2(target_z - AGENT_CAMERA_HEIGHT, np.hypot(*(obj.position[:2] - xy))))
                    pitch += float(rng.uniform(-0.1, 0.1))
                pose = camera_pose(xy[0], xy[1], yaw, pitch=pitch)
                # a quarter-resolution frame first: most rejected viewpoints cost a quarter
                small = camera.render(pose, cfg.render_width // 2, cfg.render_height // 2)
                if not _visible_enough(obj, small, cfg, scale=4):
                    continue
                obs = camera.render(pose)
                if _visible_enough(obj, obs, cfg):
                    break
            else:
                continue  # occluded from every viewpoint tried
            wanted = None if cfg.all_visible else [obj.instance_id]
            for iid, img in crops_of_observation(obs, cfg.size, cfg.context, cfg.min_pixels, wanted).items():
                other = objects[iid]
                pixels = int((obs.instance == iid).sum())
                in_frame, fill = box_visibility(other, obs.world_T_cam, obs.intrinsics, cfg.render_width,
                                                cfg.render_height, pixels)
                if in_frame < cfg.min_in_frame or fill < cfg.min_fill:
                    continue
                rows["images"].append(img)
                rows["category"].append(OBJECT_CATEGORIES.index(other.category))
                rows["room"].append(_room_index(scene, other))
                rows["instance"].append(iid)
                rows["house"].append(house_uid(seed, cfg.generator))
                rows["view"].append(n_views)
                rows["target"].append(iid == obj.instance_id)
                rows["pixels"].append(pixels)
                rows["distance"].append(float(np.hypot(*(other.position[:2] - xy))))
                rows["in_frame"].append(in_frame)
                rows["fill"].append(fill)
            n_views += 1
    if not rows["images"]:
        return CropSet.empty(cfg.size)
    dtypes = {"images": np.uint8, "target": bool, "distance": np.float32, "in_frame": np.float32, "fill": np.float32}
    return CropSet(*(np.asarray(rows[f], dtype=dtypes.get(f, np.int32)) for f in CropSet.FIELDS),
                   meta={"houses": [house_uid(seed, cfg.generator)], "n_views": n_views})


def _save_npz(path: Path, crops: CropSet) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    os.close(fd)
    with open(tmp, "wb") as fh:
        np.savez(fh, **{f: getattr(crops, f) for f in CropSet.FIELDS})
    os.replace(tmp, path)  # atomic: a reader never sees half a file


def _load_npz(path: Path) -> CropSet:
    with np.load(path) as data:
        return CropSet(*(data[f] for f in CropSet.FIELDS))


def _cached_house(args) -> CropSet:
    seed, cfg, cache_dir, kind = args
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    make = house_goal_crops if kind == "goal" else house_crops
    if cache_dir is None:
        return make(seed, cfg)
    path = Path(cache_dir) / cfg.key() / f"{kind}_{seed}.npz"
    if path.exists():
        try:
            return _load_npz(path)
        except (OSError, ValueError, KeyError):
            pass  # a damaged file: render again
    crops = make(seed, cfg)
    _save_npz(path, crops)
    return crops


def load_crops(seeds, config: CropConfig | None = None, cache_dir="default", workers: int = 1,
               progress: bool = True, desc: str = "rendering crops", kind: str = "house") -> CropSet:
    """Crops of many procedural houses, rendered once and cached.

    Parameters
    ----------
    seeds : iterable of int
        House seeds.
    config : CropConfig
    cache_dir : path, "default" or None
        Per-house cache root (``"default"``: :func:`default_cache_dir`); None renders without caching.
    workers : int
        Processes rendering houses in parallel (results do not depend on it).
    progress : bool
        Show a tqdm bar.
    kind : {"house", "goal"}
        ``"house"``: :func:`house_crops` (views aimed at every object); ``"goal"``:
        :func:`house_goal_crops` (one image-goal crop per instance that shares its category).

    Returns
    -------
    CropSet
        In the order of ``seeds``; ``meta["houses"]`` lists them.
    """
    from tqdm import tqdm

    if kind not in ("house", "goal"):
        raise ValueError(f"kind must be 'house' or 'goal', got {kind!r}")
    cfg = config or CropConfig()
    seeds = [int(s) for s in seeds]
    if isinstance(cache_dir, str) and cache_dir == "default":
        cache_dir = default_cache_dir()
    jobs = [(s, cfg, None if cache_dir is None else str(cache_dir), kind) for s in seeds]
    if workers > 1:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(workers) as pool:
            parts = list(tqdm(pool.imap(_cached_house, jobs), total=len(jobs), desc=desc, disable=not progress))
    else:
        parts = [_cached_house(j) for j in tqdm(jobs, desc=desc, disable=not progress)]
    return CropSet.concat(parts, meta={"houses": [house_uid(s, cfg.generator) for s in seeds],
                                       "config": asdict(cfg), "key": cfg.key()})


def goal_view_crop(scene, grid, instance_id: int, rng, config: CropConfig | None = None, camera=None):
    """The crop of an instance in an image-goal view (:func:`lognav.sim.views.goal_view_pose`).

    Parameters
    ----------
    scene : Scene
    grid : NavGrid
    instance_id : int
    rng : numpy.random.Generator
    config : CropConfig
        Frame size and cropping rule.
    camera : Camera, optional
        Renders at ``config``'s frame size; built if not given.

    Returns
    -------
    (s, s, 3) uint8, or None if no navigable point 1-2 m away sees the instance
    """
    cfg = config or CropConfig()
    camera = camera or Camera(scene, CameraConfig(width=cfg.render_width, height=cfg.render_height, hfov_deg=cfg.hfov_deg))
    pose = goal_view_pose(scene, grid, instance_id, rng, camera=camera)
    if pose is None:
        return None
    obs = camera.render(pose)
    mask = obs.instance == instance_id
    if mask.sum() < 4:
        return None
    return crop_instance(obs.rgb, mask, cfg.size, cfg.context)


def house_goal_crops(seed: int, config: CropConfig | None = None, scene=None, grid=None) -> CropSet:
    """Image-goal crops of one house: one per instance whose category has two or more instances.

    Each is :func:`goal_view_crop` of the instance (a view 1-2 m away that sees it well, as an
    InstanceNav image goal), seeded by ``(seed, instance_id)``.

    Returns
    -------
    CropSet
        ``target`` is True, ``view`` is -1, ``distance`` the camera's distance [m].
    """
    cfg = config or CropConfig()
    if cfg.generator not in GENERATORS:
        raise ValueError(f"unknown house generator {cfg.generator!r}; expected one of {', '.join(GENERATORS)}")
    scene = scene if scene is not None else generate(seed, cfg.generator)
    grid = grid if grid is not None else NavGrid(scene)
    camera = Camera(scene, CameraConfig(width=cfg.render_width, height=cfg.render_height, hfov_deg=cfg.hfov_deg))
    counts = {}
    for o in scene.objects:
        counts[o.category] = counts.get(o.category, 0) + 1
    rows = {k: [] for k in CropSet.FIELDS}
    for obj in scene.objects:
        if counts[obj.category] < 2:
            continue
        rng = np.random.default_rng([int(seed), int(obj.instance_id), 104_729])  # salt: other draws stay independent
        pose = goal_view_pose(scene, grid, obj.instance_id, rng, camera=camera)
        if pose is None:
            continue
        obs = camera.render(pose)
        mask = obs.instance == obj.instance_id
        pixels = int(mask.sum())
        if pixels < 4:
            continue
        in_frame, fill = box_visibility(obj, obs.world_T_cam, obs.intrinsics, cfg.render_width, cfg.render_height, pixels)
        rows["images"].append(crop_instance(obs.rgb, mask, cfg.size, cfg.context))
        rows["category"].append(OBJECT_CATEGORIES.index(obj.category))
        rows["room"].append(_room_index(scene, obj))
        rows["instance"].append(obj.instance_id)
        rows["house"].append(house_uid(seed, cfg.generator))
        rows["view"].append(-1)
        rows["target"].append(True)
        rows["pixels"].append(pixels)
        rows["distance"].append(float(np.hypot(*(obj.position[:2] - pose[:2, 3]))))
        rows["in_frame"].append(in_frame)
        rows["fill"].append(fill)
    if not rows["images"]:
        return CropSet.empty(cfg.size)
    dtypes = {"images": np.uint8, "target": bool, "distance": np.float32, "in_frame": np.float32, "fill": np.float32}
    return CropSet(*(np.asarray(rows[f], dtype=dtypes.get(f, np.int32)) for f in CropSet.FIELDS),
                   meta={"houses": [house_uid(seed, cfg.generator)]})
