"""From a posed RGB-D recording to the scene memory (the map bundle), cached by content.

Pipeline (all from what the robot recorded; no ground truth):

1. occupancy from depth (:mod:`lognav.memory.occupancy`);
2. object tracks: crops of the segmenter's masks through the image tower, named zero-shot
   (:mod:`lognav.memory.observations`);
3. the topometric graph G from the occupancy, rooms typed from the tracks inside them
   (:mod:`lognav.memory.topology`);
4. the neural field F trained on back-projected points: vision targets = the track's embedding,
   semantic targets = "{label} in the {room}", region targets = the room type
   (:mod:`lognav.memory.field`);
5. P*: a voxel-uniform sample of the observed surface points, scored by queries.

:func:`build_map` runs it; :func:`cached_map` keys the result by the recording's content, the
configs and the encoder, so notebooks and tables reuse one map per scene. Exploring a house to
get the recording is not memory's business: :mod:`lognav.pipeline` does both.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..determinism import torch_threads
from ..encoders import load_encoder
from ..encoders.crops import crop_instance
from ..grid import GridFrame
from ..io.cache import cache_dir as cache_dir_of
from ..io.recording import Recording
from ..provenance import code_digest
from ..sim.camera import backproject_grid
from .bundle import BundleError, MapBundle, load_bundle
from .field import FieldConfig, FieldTrainingData, train_field
from .observations import label_tracks
from .floor import FloorEvidence, FloorEvidenceConfig, rooms_occupancy
from .occupancy import DEPTH_COLUMNS, OccupancyConfig, OccupancyMap, recording_occupancy_config
from .topology import build_topology


@dataclass(frozen=True)
class MappingConfig:
    """Parameters of the mapping pipeline."""

    frame_stride: int = 1
    """Use every n-th recorded frame."""
    point_stride: int = 4
    """Back-project every n-th pixel row and column for the field's training points."""
    min_mask_pixels: int = 300
    """Masks smaller than this at 320 x 240 (scaled with the recording's pixel count) are not
    cropped; the image tower was trained on crops of at least 300 pixels at that size."""
    crop_size: int = 64
    """Side of the crops fed to the image tower [px]."""
    max_crops_per_track: int = 24
    """Crops encoded per track (spread over its frames)."""
    max_training_points: int = 400_000
    """Training points kept (uniformly subsampled)."""
    query_voxel: float = 0.1
    """Voxel size of the query sample P* [m]."""
    max_query_points: int = 100_000
    """Cap on P*."""
    ceiling_height: float = 2.3
    """Points above this are ceiling (not queried) [m]."""
    floor_height: float = 0.05
    """Points below this are floor [m]."""
    occupancy: OccupancyConfig | None = None
    """Occupancy mapping; ``None``: the config the recording was explored with
    (:func:`lognav.memory.occupancy.recording_occupancy_config`), so the bundle's map is the one
    the robot planned on."""
    field: FieldConfig = FieldConfig()
    """Neural field."""


def _backproject(depth, K, world_T_cam, stride):
    """Valid samples of :func:`lognav.sim.camera.backproject_grid`: points, depths, rows, columns."""
    p_world, valid, v, u = backproject_grid(depth, K, world_T_cam, stride)
    return p_world[valid], depth[v[valid], u[valid]], v[valid], u[valid]


def _voxel_sample(points: np.ndarray, voxel: float, cap: int, rng) -> np.ndarray:
    keys = np.floor(points / voxel).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    sample = points[np.sort(first)]
    if len(sample) > cap:
        sample = sample[rng.choice(len(sample), cap, replace=False)]
    return sample


@dataclass
class Observations:
    """What the mapping pipeline extracted from a recording before the field is trained.

    Attributes
    ----------
    occupancy : OccupancyMap
        The map the robot planned on.
    tracks : list of lognav.memory.observations.Track
    graph : lognav.memory.topology.TopoGraph
    data : FieldTrainingData
        The field's supervision (points, depths, distinct targets, per-point target ids).
    track_ids : (n,) int32, the mask track of each training point (0 = structure)
    query_points : (m, 3) float32, world frame [m], P*
    durations : dict, seconds per stage
    """

    occupancy: object
    tracks: list
    graph: object
    data: FieldTrainingData
    track_ids: np.ndarray
    query_points: np.ndarray
    durations: dict
    rooms_occupancy: object = None
    """The occupancy the rooms were segmented on: free cells seen to have no floor made unknown
    (:func:`lognav.memory.floor.rooms_occupancy`)."""


@dataclass
class FramePoints:
    """What every recorded frame gave: its depth folded into the occupancy, its points, its crops.

    Attributes
    ----------
    occupancy : OccupancyMap
    points : (n, 3) float32, world frame [m], back-projected depth pixels (every
        ``MappingConfig.point_stride``-th row and column)
    depth : (n,) float32 [m], the z-depth each point was seen at
    track_ids : (n,) int32, the segmenter's mask track of each point (0 = structure)
    crops : dict, track id -> list of (s, s, 3) uint8 crops (an even spread over its views)
    floor : FloorEvidence, where the floor was looked for and not seen
    """

    occupancy: OccupancyMap
    points: np.ndarray
    depth: np.ndarray
    track_ids: np.ndarray
    crops: dict
    floor: FloorEvidence | None = None


def integrate_frames(rec, cfg: MappingConfig, progress: bool = True) -> FramePoints:
    """Stage 1: fold every frame's depth into the occupancy; keep its points and mask crops."""
    occupancy = OccupancyMap(cfg.occupancy or recording_occupancy_config(rec))
    occ_cfg = occupancy.config
    lo, hi = rec.depth_range
    floor = FloorEvidence(FloorEvidenceConfig(floor_band=occ_cfg.floor_band, depth_range=(lo, hi - 0.05)))
    pts, depths, tracks_of_pts = [], [], []
    crops: dict = {}
    min_pixels = cfg.min_mask_pixels * rec.width * rec.height / (320 * 240)
    for i in tqdm(range(0, len(rec), cfg.frame_stride), desc="frames", disable=not progress, leave=False):
        frame = rec.frame(i)
        occupancy.integrate(frame.depth, rec.intrinsics, frame.world_T_cam)
        floor.add(frame.depth, rec.intrinsics, frame.world_T_cam,
                  occ_cfg.pixel_stride or max(1, frame.depth.shape[1] // DEPTH_COLUMNS))
        p, z, v, u = _backproject(frame.depth, rec.intrinsics, frame.world_T_cam, cfg.point_stride)
        track = frame.masks[v, u] if frame.masks is not None else np.zeros(len(z), np.int32)
        pts.append(p.astype(np.float32)); depths.append(z.astype(np.float32)); tracks_of_pts.append(track.astype(np.int32))
        if frame.masks is None:
            continue
        ids, counts = np.unique(frame.masks[frame.masks > 0], return_counts=True)
        for t, n in zip(ids, counts):
            if n < min_pixels:
                continue
            crop = crop_instance(frame.rgb, frame.masks == t, cfg.crop_size)
            if crop is not None:
                crops.setdefault(int(t), []).append(crop)
    for t, cs in crops.items():
        if len(cs) > cfg.max_crops_per_track:
            keep = np.linspace(0, len(cs) - 1, cfg.max_crops_per_track).round().astype(int)
            crops[t] = [cs[k] for k in keep]
    return FramePoints(occupancy, np.concatenate(pts), np.concatenate(depths), np.concatenate(tracks_of_pts), crops,
                       floor)


def label_and_graph(frames: FramePoints, encoder):
    """Stage 2-3: name each track with the image tower; extract G, rooms typed from the tracks.

    Returns
    -------
    (list of lognav.memory.observations.Track, lognav.memory.topology.TopoGraph, dict seconds)
    """
    t0 = time.perf_counter()
    track_points = {t: frames.points[frames.track_ids == t] for t in frames.crops}
    tracks = label_tracks(frames.crops, track_points, encoder)
    t1 = time.perf_counter()
    observations = [(float(tr.centroid[0]), float(tr.centroid[1]), tr.label, tr.confidence) for tr in tracks]
    # rooms without the free space carved over places seen to have no floor (outside an open door)
    graph = build_topology(rooms_occupancy(frames.occupancy, frames.floor), observations)
    return tracks, graph, {"tracks": t1 - t0, "graph": time.perf_counter() - t1}


def field_targets(frames: FramePoints, tracks, graph, encoder, cfg: MappingConfig, rng):
    """Stage 4-5: the field's supervision from the points, the tracks and G; and P*.

    Returns
    -------
    (FieldTrainingData, (n,) int32 track id per training point, (m, 3) float32 P* world frame [m])
    """
    points, depth, track_ids = frames.points, frames.depth, frames.track_ids
    keep = (points[:, 2] < cfg.ceiling_height)
    points, depth, track_ids = points[keep], depth[keep], track_ids[keep]
    if len(points) > cfg.max_training_points:
        sel = rng.choice(len(points), cfg.max_training_points, replace=False)
        points, depth, track_ids = points[sel], depth[sel], track_ids[sel]
    room_types = room_types_at(graph, points[:, :2])  # (n,) str, "" outside every region
    structure = np.where(points[:, 2] < cfg.floor_height, "floor", "wall")
    by_track = {tr.track_id: tr for tr in tracks}
    labels = np.array([by_track[t].label if t in by_track else s for t, s in zip(track_ids, structure)])
    vision_keys = [f"a {k}" for k in ("wall", "floor")]
    vision_vectors = list(encoder.encode_text(vision_keys))
    vision_index = {("structure", "wall"): 0, ("structure", "floor"): 1}
    for tr in tracks:
        vision_index[("track", tr.track_id)] = len(vision_vectors)
        vision_vectors.append(tr.embedding)
    vision_ids = np.array([vision_index[("track", t)] if t in by_track else vision_index[("structure", s)]
                           for t, s in zip(track_ids, structure)])
    semantic_text = np.array([f"{lab} in the {room}" if room else lab for lab, room in zip(labels, room_types)])
    sem_keys, sem_ids = np.unique(semantic_text, return_inverse=True)
    region_text = np.array([f"a {room}" if room else "outside" for room in room_types])
    reg_keys, reg_ids = np.unique(region_text, return_inverse=True)
    targets = {"vision": np.asarray(vision_vectors, np.float32), "semantic": encoder.encode_text(list(sem_keys)),
               "region": encoder.encode_text(list(reg_keys))}
    target_ids = {"vision": vision_ids, "semantic": sem_ids.astype(np.int64), "region": reg_ids.astype(np.int64)}
    inst = [tr for tr in tracks if tr.instance_embedding is not None]
    if inst:
        inst_index = {tr.track_id: k for k, tr in enumerate(inst)}
        targets["instance"] = np.stack([tr.instance_embedding for tr in inst]).astype(np.float32)
        target_ids["instance"] = np.array([inst_index.get(t, -1) for t in track_ids], np.int64)
    data = FieldTrainingData(points, depth, targets, target_ids)
    query_points = _voxel_sample(points[points[:, 2] >= cfg.floor_height], cfg.query_voxel, cfg.max_query_points, rng)
    return data, track_ids, query_points


def observe(recording, encoder=None, config: MappingConfig | None = None, progress: bool = True) -> Observations:
    """Everything before the field is trained: :func:`integrate_frames`, :func:`label_and_graph`,
    :func:`field_targets`.

    Parameters
    ----------
    recording : lognav.io.recording.Recording or path
    encoder : Encoder or name, optional
    config : MappingConfig

    Returns
    -------
    Observations
    """
    cfg = config or MappingConfig()
    rec = recording if isinstance(recording, Recording) else Recording(recording)
    encoder = load_encoder(encoder)
    rng = np.random.default_rng(cfg.field.seed)
    t0 = time.perf_counter()
    with torch_threads(1):  # the same observations on any core count (lognav.determinism)
        frames = integrate_frames(rec, cfg, progress)
        durations = {"frames": time.perf_counter() - t0}
        tracks, graph, stage_seconds = label_and_graph(frames, encoder)
        durations.update(stage_seconds)
        t1 = time.perf_counter()
        data, track_ids, query_points = field_targets(frames, tracks, graph, encoder, cfg, rng)
        durations["targets"] = time.perf_counter() - t1
    return Observations(frames.occupancy, tracks, graph, data, track_ids, query_points, durations,
                        rooms_occupancy(frames.occupancy, frames.floor))


def build_map(recording, encoder=None, config: MappingConfig | None = None, progress: bool = True):
    """Build the scene memory from a recording: :func:`observe`, then train the field.

    Parameters
    ----------
    recording : lognav.io.recording.Recording or path
    encoder : Encoder or name, optional (default: the package's image tower + Sentence-BERT)
    config : MappingConfig

    Returns
    -------
    lognav.memory.bundle.MapBundle
    """
    cfg = config or MappingConfig()
    rec = recording if isinstance(recording, Recording) else Recording(recording)
    encoder = load_encoder(encoder)
    t0 = time.perf_counter()
    obs = observe(rec, encoder, cfg, progress)
    field_net, field_log = train_observations(obs, cfg.field, progress)
    durations = dict(obs.durations, field=field_log["seconds"], total=time.perf_counter() - t0)
    return bundle_from(obs, field_net, rec, encoder, cfg, durations, field_log)


def train_observations(obs: Observations, config: FieldConfig, progress: bool = True):
    """Train the field on an :class:`Observations`' supervision; returns ``(field, log)``."""
    from dataclasses import replace

    # the heads live in the encoder's space (384-d for Sentence-BERT, 512-d for CLIP ViT-B/32)
    field_cfg = replace(config, embedding_dim=int(obs.data.targets["semantic"].shape[1]))
    with torch_threads(1):  # the same field on any core count (lognav.determinism)
        return train_field(obs.data, field_cfg, progress=progress)


def bundle_from(obs: Observations, field_net, rec, encoder, cfg: MappingConfig, durations: dict, field_log: dict):
    """Assemble the :class:`~lognav.memory.bundle.MapBundle` of a trained field."""
    return MapBundle(
        field=field_net, graph=obs.graph.to_dict(), occupancy=obs.occupancy, points=obs.query_points,
        intrinsics=rec.intrinsics, encoder={"name": encoder.name},
        tracks=[{"track_id": tr.track_id, "label": tr.label, "confidence": round(tr.confidence, 4),
                 "centroid": np.round(tr.centroid, 3).tolist(), "n_views": tr.n_views} for tr in obs.tracks],
        metadata={"recording": str(rec.folder), "scene": rec.meta.get("scene"),
                  "frames_used": len(range(0, len(rec), cfg.frame_stride)),
                  "durations_s": {k: round(v, 2) for k, v in durations.items()}, "field_log": field_log,
                  "mapping_config": _config_dict(cfg)},
    )


def room_types_at(graph, xy: np.ndarray) -> np.ndarray:
    """(n,) str: the room type of the region under each 2D point (``""`` outside every region)."""
    out = np.full(len(xy), "", dtype=object)
    if graph.labels is None or not graph.labels.size:
        return np.array([graph.graph.nodes[r]["room_type"] if (r := graph.region_of(p)) else "" for p in xy], dtype=object)
    frame = GridFrame.of(graph.origin, graph.resolution, graph.labels.shape)
    rc = frame.to_cells(xy)
    inside = frame.inside(rc)
    label = np.zeros(len(xy), int)
    label[inside] = graph.labels[rc[inside, 0], rc[inside, 1]]
    for k in np.unique(label):
        rid = f"region_{k - 1}"
        if k > 0 and rid in graph.graph:
            out[label == k] = graph.graph.nodes[rid].get("room_type", "") or ""
    return out


def _config_dict(cfg: MappingConfig) -> dict:
    return json.loads(json.dumps(asdict(cfg), default=str))


def recording_digest(folder) -> str:
    """sha256 over a recording's meta, poses and image files (its content, not its path)."""
    folder = Path(folder)
    h = hashlib.sha256()
    for name in ("meta.json", "poses.jsonl"):
        h.update((folder / name).read_bytes())
    for sub in ("rgb", "depth", "masks"):
        for p in sorted((folder / sub).glob("*.png")) if (folder / sub).exists() else []:
            h.update(p.name.encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def map_cache_path(recording_folder, encoder=None, config: MappingConfig | None = None, cache_dir=None) -> Path:
    """Where :func:`cached_map` keeps the bundle of this recording, config and encoder.

    The key hashes the recording's files, the mapping config, the encoder name and its weights
    file (if it has one) and the core library's source (:func:`lognav.provenance.code_digest`),
    so any change rebuilds.
    """
    cfg = config or MappingConfig()
    encoder = load_encoder(encoder)
    h = hashlib.sha256(code_digest().encode())
    h.update(recording_digest(recording_folder).encode())
    h.update(json.dumps(_config_dict(cfg), sort_keys=True).encode())
    h.update(str(encoder.name).encode())
    weights = getattr(encoder, "weights_path", None)
    if weights and Path(weights).exists():
        h.update(Path(weights).read_bytes())
    folder = Path(cache_dir) if cache_dir else cache_dir_of("maps")
    return folder / f"{h.hexdigest()[:24]}.lognav-map"


def cached_map(recording_folder, encoder=None, config: MappingConfig | None = None, cache_dir=None,
               progress: bool = True):
    """:func:`build_map`, reusing a bundle built before from the same content (:func:`map_cache_path`).

    Returns
    -------
    (MapBundle, Path of the cached bundle)
    """
    cfg = config or MappingConfig()
    encoder = load_encoder(encoder)
    path = map_cache_path(recording_folder, encoder, cfg, cache_dir)
    if path.exists():
        try:
            return load_bundle(path), path
        except BundleError:
            path.unlink()  # a corrupted cache entry is rebuilt
    bundle = build_map(recording_folder, encoder, cfg, progress)
    bundle.save(path)
    return bundle, path
