"""``lognav bench topology``: the topometric graph scored against the houses' ground truth.

For each house the observed occupancy is built (by frontier exploration when
:mod:`lognav.explore.frontier` is available, else by :func:`scan_occupancy`), the graph is
extracted from it (:func:`lognav.memory.topology.build_topology`, which sees nothing but the
occupancy and the object observations), and then, for evaluation only, compared with the scene:

Rooms
    Predicted region extents and ground-truth room polygons are rasterised on the occupancy grid;
    pairs are matched one-to-one (Hungarian, :func:`scipy.optimize.linear_sum_assignment` on IoU)
    and a pair counts when ``IoU >= 0.5``. ``precision = matched / predicted``, ``recall =
    matched / ground-truth``. Rooms joined by an *opening* (``Door.kind == "opening"``: open plan,
    no wall between them) cannot be told apart from geometry, so two scores are given: **merged**
    (ground-truth rooms joined by openings merged into one room; the targets, P/R >= 0.9 on the
    procedural and >= 0.85 on the ProcTHOR houses, apply to this one) and **as given**.
Doors
    Entrance vertices of kind ``"door"`` against ground-truth doors of kind ``"door"`` between two
    rooms (doors to the outside excluded; doors inside one merged room too), matched one-to-one
    within 0.5 m; precision and recall as above.
Room types
    Accuracy over matched (merged) rooms: right when the predicted type is the type of (one of) the
    ground-truth room(s). Three sets of object observations type the same regions: the **image
    tower's** tracks (the system's own: ``source="record"``, the mapping pipeline of
    :func:`lognav.memory.mapping.observe` on the exploration's RGB-D recording, the headline),
    ``none`` (region shape and size only) and ``oracle`` (ground-truth categories and positions of
    the objects whose footprint the map observed; an upper bound for the typing rule).

Houses: the ten default procedural evaluation houses (:data:`lognav.seeds.DEFAULT_EVAL_HOUSES`)
and the ten shipped ProcTHOR houses. The segmentation parameters were chosen on tuning houses
(:data:`lognav.seeds.TUNE_HOUSE_SEEDS`) only. ProcTHOR has no tuning split (the ten houses are all
the data); the lintel doorway rule was designed after looking at one of them (a door filling a
whole wall), so the ProcTHOR door figures are optimistic.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..encoders import load_encoder
from ..eval.matching import (
    DOOR_DISTANCE,
    ROOM_IOU,
    iou_matrix,
    match_by_distance,
    match_by_iou,
    precision_recall,
)
from ..explore.frontier import ExplorationConfig, explore
from ..io.cache import cache_root
from ..memory.mapping import MappingConfig
from ..memory.mapping import observe as observe_recording
from ..memory.occupancy import OCCUPIED, OccupancyConfig, OccupancyMap
from ..memory.topology import build_topology
from ..pipeline import in_processes, record_scene, record_scenes
from ..provenance import provenance, write_json
from ..scenes.model import Scene
from ..scenes.navigability import NavGrid
from ..seeds import DEFAULT_EVAL_HOUSES, EVAL_HOUSE_SEEDS, TUNE_HOUSE_SEEDS
from ..sim.camera import Camera, CameraConfig, camera_pose
from ..eval.suites import house_suites

TUNE_ROW_HOUSES = (*range(9000, 9006), *range(9020, 9024))
"""Procedural (row) houses of ``split="tune"``: tuning seeds."""
TUNE_HOMES = tuple(range(9000, 9020))
"""Realistic homes of ``split="tune"``: the twenty tuning seeds the segmentation rules were tuned on."""
HOME_HOUSES = tuple(EVAL_HOUSE_SEEDS[:20])
"""The homes suite of the topology benchmark: twenty evaluation seeds (ten hold only ~5 rooms under
2 m^2, too few for their recall to mean much; navigation, far dearer per house, keeps to ten)."""

OUTSIDE_SHARE = 0.5
"""A predicted region with less than this share of its cells inside the house's rooms lies outside it."""

SMALL_ROOM_AREA = 2.0
"""Rooms (merged over openings) under this floor area [m^2] are scored apart too: closets, pantries, toilets."""


# -- observed occupancy ------------------------------------------------------------------------------
def scan_occupancy(scene: Scene, n_poses: int = 150, seed: int = 0, n_yaws: int = 8, width: int = 160,
                   height: int = 120, config: OccupancyConfig | None = None) -> OccupancyMap:
    """Observed occupancy from depth rendered at many navigable poses (a development stand-in for
    exploration).

    Poses are drawn uniformly over the ground-truth traversable area (the only use of ground
    truth: where the camera stands); at each, ``n_yaws`` evenly spaced headings are rendered and
    integrated. The map itself only holds what the depth images show.

    Parameters
    ----------
    scene : Scene
    n_poses : int
        Camera positions.
    seed : int
        Seed of the positions and heading offsets.
    n_yaws : int
        Headings per position.
    width, height : int [px]
        Depth image size (the paper's 79 deg horizontal field of view).
    config : OccupancyConfig, optional
        Mapping parameters; default: :meth:`OccupancyConfig.for_width` (160 depth columns).

    Returns
    -------
    OccupancyMap
    """
    grid = NavGrid(scene)
    rng = np.random.default_rng(seed)
    cam = Camera(scene, CameraConfig(width=width, height=height))
    occ = OccupancyMap(config or OccupancyConfig.for_width(width))
    for x, y in grid.sample_positions(n_poses, rng):
        yaw0 = rng.uniform(0, 2 * np.pi)
        for k in range(n_yaws):
            obs = cam.render(camera_pose(x, y, yaw0 + 2 * np.pi * k / n_yaws))
            occ.integrate(obs.depth, obs.intrinsics, obs.world_T_cam)
    return occ


def observe(scene: Scene, source: str = "record", seed: int = 0, n_poses: int = 150, width: int = 320,
            height: int = 240, info: dict | None = None, encoder=None, cache_dir=None):
    """The observed occupancy of a house, and the image tower's object observations when recorded.

    Parameters
    ----------
    scene : Scene
    source : {"record", "explore", "scan"}
        ``record``: frontier exploration from a start drawn by ``seed`` recorded at ``width`` x
        ``height`` (cached, :func:`lognav.pipeline.record_scene`; the same recording the
        query benchmark maps) and read back through the mapping pipeline, whose image-tower tracks
        are the object observations; ``explore``: exploration without recording (occupancy only);
        ``scan``: :func:`scan_occupancy`.
    seed, n_poses, width, height
        See :func:`scan_occupancy` and :func:`lognav.explore.frontier.explore`.
    info : dict, optional
        Filled with the exploration's summary (coverage of the true navigable area: evaluation only).
    encoder : Encoder or name, optional
        For ``record`` (default: the package's image tower).
    cache_dir : path, optional
        Root of the recording cache for ``record``.

    Returns
    -------
    (OccupancyMap, list of (x, y, category, confidence) or None)
    """
    if source == "record":

        folder, summary = record_scene(scene, ExplorationConfig(width=width, height=height), seed=seed,
                                       cache_dir=cache_dir, progress=False)
        obs = observe_recording(folder, encoder, MappingConfig(), progress=False)
        if info is not None:
            info.update(coverage=round(float(summary["coverage"]), 4), stop_reason=summary["stop_reason"],
                        n_frames=int(summary["n_frames"]), path_length_m=round(float(summary["path_length_m"]), 2),
                        n_tracks=len(obs.tracks))
        tracks = [(float(t.centroid[0]), float(t.centroid[1]), t.label, t.confidence) for t in obs.tracks]
        return obs.rooms_occupancy, tracks  # the rooms' map, as the mapping pipeline segments them
    if source == "explore":

        result = explore(scene, ExplorationConfig(width=width, height=height), seed=seed, progress=False)
        if info is not None:
            info.update(coverage=round(float(result.coverage), 4), stop_reason=result.stop_reason,
                        n_frames=int(result.n_frames), path_length_m=round(float(result.path_length), 2))
        return result.occupancy, None
    if source == "scan":
        if info is not None:
            info.update(n_poses=n_poses)
        return scan_occupancy(scene, n_poses=n_poses, seed=seed, width=width, height=height), None
    raise ValueError(f"source must be 'record', 'explore' or 'scan', got {source!r}")


def oracle_objects(scene: Scene, occupancy: OccupancyMap) -> list:
    """ORACLE object observations: ground-truth category and position of every object whose
    footprint the map observed as occupied (to evaluate the room-type rule in isolation; never the
    system's input in a paper table).

    Returns
    -------
    list of (x, y, category, confidence=1.0)
    """
    occupied = occupancy.grid == OCCUPIED
    out = []
    for o in scene.objects:
        mask = rasterize_polygon(o.footprint(), occupancy.origin, occupancy.resolution, occupied.shape)
        if not mask.any():  # smaller than a cell: its centre cell
            rc = occupancy.to_cells(o.position[None, :2])[0]
            if 0 <= rc[0] < mask.shape[0] and 0 <= rc[1] < mask.shape[1]:
                mask[rc[0], rc[1]] = True
        if (mask & occupied).any():
            out.append((float(o.position[0]), float(o.position[1]), o.category, 1.0))
    return out


# -- ground truth on the grid --------------------------------------------------------------------------
def rasterize_polygon(polygon, origin, resolution: float, shape) -> np.ndarray:
    """(rows, cols) bool: cells whose centre lies inside ``polygon`` ((n, 2) [m])."""
    from skimage.draw import polygon as fill_polygon

    mask = np.zeros(shape, bool)
    rc = (np.asarray(polygon, float) - np.asarray(origin)) / resolution - 0.5
    rr, cc = fill_polygon(rc[:, 1], rc[:, 0], shape)
    mask[rr, cc] = True
    return mask


def opening_groups(scene: Scene) -> list[list[str]]:
    """Room ids grouped by openings (open-plan joins), each group sorted, groups in room order."""
    parent = {r.room_id: r.room_id for r in scene.rooms}

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for d in scene.doors:
        if d.kind == "opening" and None not in d.rooms:
            parent[find(d.rooms[0])] = find(d.rooms[1])
    groups: dict = {}
    for r in scene.rooms:
        groups.setdefault(find(r.room_id), []).append(r.room_id)
    return list(groups.values())


def gt_rooms(scene: Scene, origin, resolution: float, shape, merged: bool) -> tuple[list[np.ndarray], list[set]]:
    """Ground-truth room masks and their type sets, as given or merged over openings."""
    masks = {r.room_id: rasterize_polygon(r.polygon, origin, resolution, shape) for r in scene.rooms}
    types = {r.room_id: str(r.room_type) for r in scene.rooms}
    groups = opening_groups(scene) if merged else [[r.room_id] for r in scene.rooms]
    out_masks, out_types = [], []
    for g in groups:
        m = np.zeros(shape, bool)
        for rid in g:
            m |= masks[rid]
        out_masks.append(m)
        out_types.append({types[rid] for rid in g})
    return out_masks, out_types


def gt_doors(scene: Scene) -> np.ndarray:
    """(n, 2) float [m]: doors (kind "door") between two rooms not joined by an opening."""
    group_of = {rid: i for i, g in enumerate(opening_groups(scene)) for rid in g}
    pts = [d.position for d in scene.doors
           if d.kind == "door" and None not in d.rooms and group_of[d.rooms[0]] != group_of[d.rooms[1]]]
    return np.array(pts, float).reshape(-1, 2)


def score_house(graph, scene: Scene, shape, origin, resolution: float) -> dict:
    """Room, door and room-type counts of one extracted graph against its scene.

    Parameters
    ----------
    graph : lognav.memory.topology.TopoGraph
    scene : Scene
        Ground truth (evaluation only).
    shape, origin, resolution
        The grid rooms are rasterised on [cells, m, m].

    Returns
    -------
    dict of counts and per-house P/R.
    """
    pred_masks = [graph.region_mask(rid, origin, resolution, shape) for rid in graph.region_ids]
    pred_types = [graph.graph.nodes[rid]["room_type"] for rid in graph.region_ids]
    out = {"n_pred_rooms": len(pred_masks)}
    for mode in ("merged", "as_given"):
        masks, types = gt_rooms(scene, origin, resolution, shape, merged=(mode == "merged"))
        iou = iou_matrix(pred_masks, masks)
        pairs = match_by_iou(iou)
        p, r = precision_recall(len(pairs), len(pred_masks), len(masks))
        out[f"{mode}_n_gt_rooms"] = len(masks)
        out[f"{mode}_n_matched_rooms"] = len(pairs)
        out[f"{mode}_room_precision"] = p
        out[f"{mode}_room_recall"] = r
        out[f"{mode}_mean_iou"] = float(np.mean([iou[i, j] for i, j in pairs])) if pairs else 0.0
        out[f"{mode}_n_type_correct"] = int(sum(pred_types[i] in types[j] for i, j in pairs))
        if mode == "merged":
            # a region mostly outside every room (free space seen through an exterior door or window)
            house = np.logical_or.reduce(masks) if masks else np.zeros(shape, bool)
            out["n_pred_outside"] = int(sum((m & house).sum() < OUTSIDE_SHARE * m.sum() for m in pred_masks if m.any()))
            # rooms under SMALL_ROOM_AREA (closets, pantries, toilets) get their own recall
            small = [j for j, m in enumerate(masks) if m.sum() * resolution ** 2 < SMALL_ROOM_AREA]
            out["small_n_gt_rooms"] = len(small)
            out["small_n_matched_rooms"] = sum(j in small for _, j in pairs)
            out["type_pairs"] = [["/".join(sorted(types[j])), pred_types[i]] for i, j in pairs]
    doors_gt = gt_doors(scene)
    doors_pred = np.array([graph.graph.nodes[e]["position"] for e in graph.entrance_ids
                           if graph.graph.nodes[e]["entrance_kind"] == "door"], float).reshape(-1, 2)
    pairs = match_by_distance(doors_pred, doors_gt)
    p, r = precision_recall(len(pairs), len(doors_pred), len(doors_gt))
    out.update(n_pred_doors=len(doors_pred), n_gt_doors=len(doors_gt), n_matched_doors=len(pairs),
               door_precision=p, door_recall=r,
               n_passages=sum(graph.graph.nodes[e]["entrance_kind"] == "passage" for e in graph.entrance_ids))
    return out


def aggregate(houses: list[dict], prefix: str) -> dict:
    """Pooled figures of a set of houses (sums of counts, then ratios)."""
    s = lambda k: sum(h[k] for h in houses)  # noqa: E731
    out = {}
    for mode, tag in (("merged", ""), ("as_given", "_as_given")):
        p, r = precision_recall(s(f"{mode}_n_matched_rooms"), s("n_pred_rooms"), s(f"{mode}_n_gt_rooms"))
        out[f"{prefix}_room_precision{tag}"] = p
        out[f"{prefix}_room_recall{tag}"] = r
        out[f"{prefix}_room_mean_iou{tag}"] = float(np.mean([h[f"{mode}_mean_iou"] for h in houses]))
    p, r = precision_recall(s("n_matched_doors"), s("n_pred_doors"), s("n_gt_doors"))
    out[f"{prefix}_door_precision"] = p
    out[f"{prefix}_door_recall"] = r
    matched = s("merged_n_matched_rooms")
    out[f"{prefix}_room_type_accuracy"] = s("merged_n_type_correct") / matched if matched else 0.0
    return out


def type_accuracy_by_region(type_pairs) -> dict:
    """Room-typing accuracy per ground-truth region type: ``{type: [n_correct, n_matched]}`` over
    ``[gt_types, predicted]`` pairs (``gt_types`` joined by "/" for rooms merged over openings; a
    prediction is right when it is one of them, and the pair counts for each of them)."""
    out: dict = {}
    for gt, pred in type_pairs:
        names = gt.split("/")
        for t in names:
            c = out.setdefault(t, [0, 0])
            c[0] += int(pred in names)
            c[1] += 1
    return dict(sorted(out.items()))


# -- the benchmark -------------------------------------------------------------------------------------
def _houses(seeds, n_procthor: int, home_seeds=(), procthor_split: str = "eval") -> list:
    """``(set, name, loader)`` triples (:func:`lognav.eval.suites.house_suites`)."""
    return [(h.suite, h.name, h.load) for h in house_suites(seeds, n_procthor, home_seeds, procthor_split)]


def _topology_house(set_name: str, name: str, scene: Scene, source: str, seed: int, n_poses: int, width: int,
                    height: int, graphs_dir, cache_dir) -> tuple[dict, float]:
    """Observe one house, extract its graph and score it: ``(row, seconds of the extraction)``."""
    encoder = load_encoder() if source == "record" else None
    t0 = time.perf_counter()
    info: dict = {}
    occ, tracks = observe(scene, source, seed=seed, n_poses=n_poses, width=width, height=height, info=info,
                          encoder=encoder, cache_dir=cache_dir)
    t_observe = time.perf_counter() - t0
    t0 = time.perf_counter()
    graph = build_topology(occ)  # shape-only room types (no object observations)
    t_extract = time.perf_counter() - t0
    row = {"set": set_name, "house": name, "n_gt_rooms_as_given": len(scene.rooms),
           "observe_s": round(t_observe, 2), "extract_s": round(t_extract, 3), "observation": info}
    row.update(score_house(graph, scene, occ.shape, occ.origin, occ.resolution))
    row["no_objects_n_type_correct"] = row["merged_n_type_correct"]
    graph.assign_room_types(oracle_objects(scene, occ))
    row["oracle_n_type_correct"] = score_house(graph, scene, occ.shape, occ.origin, occ.resolution)["merged_n_type_correct"]
    oracle_pairs = row.pop("type_pairs")
    headline_pairs = oracle_pairs
    if tracks is not None:
        graph.assign_room_types(tracks)
        typed = score_house(graph, scene, occ.shape, occ.origin, occ.resolution)
        row["image_tower_n_type_correct"] = typed["merged_n_type_correct"]
        headline_pairs = typed["type_pairs"]
    # the headline typing: the image tower's where it ran, else the oracle's
    row["merged_n_type_correct"] = row.get("image_tower_n_type_correct", row["oracle_n_type_correct"])
    row["type_pairs"] = headline_pairs
    if graphs_dir is not None:
        graph.metadata.update(house=name, source=source,
                              room_types_from="image-tower tracks" if tracks is not None else
                              "ORACLE: ground-truth categories of the objects the map observed")
        graph.to_json(Path(graphs_dir) / f"{name}.json")
    return row, t_extract


def run(out_dir="paper_results/bench", seeds=None, n_procthor: int | None = None, home_seeds=None,
        source: str = "record",
        seed: int = 0, n_poses: int = 150, width: int = 320, height: int = 240, graphs_dir=None,
        progress: bool = True, cache_dir=None, split: str = "eval") -> dict:
    """Extract the topometric graph of every benchmark house and score it; write ``topology.json``
    (``topology_tune.json`` for ``split="tune"``).

    Parameters
    ----------
    out_dir : path
        Folder of ``topology.json``.
    seeds : sequence of int
        Procedural houses (default: the split's, :data:`~lognav.seeds.DEFAULT_EVAL_HOUSES` or
        :data:`TUNE_ROW_HOUSES`).
    n_procthor : int
        How many ProcTHOR houses of the split (default all: the ten shipped houses for ``eval``, the
        48 of ``data/procthor_tune`` for ``tune``, see :func:`~lognav.scenes.procthor.procthor_houses`).
    home_seeds : sequence of int
        Realistic homes (:func:`lognav.scenes.homes.generate_home`; default :data:`HOME_HOUSES`,
        twenty evaluation seeds, or :data:`TUNE_HOMES`), the ``homes`` set.
    split : {"eval", "tune"}
        ``tune``: the houses the segmentation rules were tuned on, every seed from
        :data:`~lognav.seeds.TUNE_HOUSE_SEEDS` (the figures a rule change is judged by before the
        evaluation houses are run).
    source : {"record", "explore", "scan"}
        Where the observed occupancy (and the object observations) come from; see :func:`observe`.
        Only ``record`` types rooms with the image tower.
    seed : int
        Seed of the exploration start / scan poses (the same for every house).
    n_poses : int
        Scan positions per house (``source="scan"``).
    width, height : int [px]
        Image size used to observe (default: the mapping pipeline's 320 x 240).
    graphs_dir : path, optional
        Also write each house's graph (typed by the image tower where available) there.
    progress : bool
        Show a progress bar.
    cache_dir : path, optional
        Root of the recording cache (default ``<repo>/.cache``).

    Returns
    -------
    dict
        The flat figures written (``<set>_room_precision`` ... see the module docstring).
    """
    t_start = time.perf_counter()
    if source not in ("record", "explore", "scan"):
        raise ValueError(f"source must be 'record', 'explore' or 'scan', got {source!r}")
    if split not in ("eval", "tune"):
        raise ValueError(f"split must be 'eval' or 'tune', got {split!r}")
    tune = split == "tune"
    seeds = tuple(seeds if seeds is not None else (TUNE_ROW_HOUSES if tune else DEFAULT_EVAL_HOUSES))
    home_seeds = tuple(home_seeds if home_seeds is not None else (TUNE_HOMES if tune else HOME_HOUSES))
    n_procthor = 10**6 if n_procthor is None else n_procthor  # all of the split's
    if tune and not all(s in TUNE_HOUSE_SEEDS for s in (*seeds, *home_seeds)):
        raise ValueError(f"split='tune' takes tuning seeds only ({TUNE_HOUSE_SEEDS}), "
                         f"got seeds {seeds}, home_seeds {home_seeds}")
    houses = [(set_name, name, load()) for set_name, name, load in _houses(seeds, n_procthor, home_seeds, split)]
    n_procthor = sum(set_name == "procthor" for set_name, *_ in houses)
    root = cache_root(cache_dir).resolve()
    if source == "record":  # the houses not recorded yet, in parallel processes
        record_scenes([(scene, ExplorationConfig(width=width, height=height), seed) for *_, scene in houses],
                      cache_dir=root, progress=progress)
    jobs = [(set_name, name, scene, source, seed, n_poses, width, height, graphs_dir, root)
            for set_name, name, scene in houses]
    # then observed and scored in parallel processes (a row does not depend on where it ran)
    results = in_processes(_topology_house, jobs, desc="topology", progress=progress)
    rows = [row for row, _ in results]
    timings = [t for _, t in results]
    figures = {}
    typings = ["image_tower", "oracle", "no_objects"] if source == "record" else ["oracle", "no_objects"]
    names = {"image_tower": "", "oracle": "_oracle_objects", "no_objects": "_no_objects"}
    by_region = {}
    for set_name in ("procedural", "procthor", "homes", None):
        sel = [r for r in rows if set_name is None or r["set"] == set_name]
        if not sel:
            continue
        if set_name is not None:
            agg = aggregate(sel, set_name)
            agg.pop(f"{set_name}_room_type_accuracy")
            figures.update(agg)
            figures[f"{set_name}_regions_outside"] = sum(r["n_pred_outside"] for r in sel)
            n_small = sum(r["small_n_gt_rooms"] for r in sel)
            figures[f"{set_name}_small_rooms"] = n_small
            if n_small:  # a suite without rooms that small has no such recall (absent, not NaN)
                figures[f"{set_name}_small_room_recall"] = sum(r["small_n_matched_rooms"] for r in sel) / n_small
            by_region[set_name] = type_accuracy_by_region([p for r in sel for p in r["type_pairs"]])
        matched = sum(r["merged_n_matched_rooms"] for r in sel)
        for typing in typings:
            key = (f"{set_name}_" if set_name else "") + "room_type_accuracy" + names[typing]
            figures[key] = sum(r[f"{typing}_n_type_correct"] for r in sel) / matched if matched else 0.0
    figures["extract_time_mean_s"] = float(np.mean(timings)) if timings else 0.0
    figures["extract_time_max_s"] = float(np.max(timings)) if timings else 0.0
    figures = {k: round(float(v), 4) for k, v in figures.items()}
    homes = {k: figures.get(f"homes_{k}", 0) for k in ("room_precision", "room_recall", "door_precision", "door_recall")}
    # targets of the suites this run holds
    targets = {}
    for suite, rooms_min in (("procedural", 0.9), ("procthor", 0.85)):
        if f"{suite}_room_precision" in figures:
            targets[f"rooms (merged) P/R >= {rooms_min:g}, {suite}"] = bool(
                figures[f"{suite}_room_precision"] >= rooms_min and figures[f"{suite}_room_recall"] >= rooms_min)
            targets[f"doors P/R >= 0.9, {suite}"] = bool(
                figures[f"{suite}_door_precision"] >= 0.9 and figures[f"{suite}_door_recall"] >= 0.9)
    if home_seeds:
        targets.update({
            "rooms (merged) P/R >= 0.9, homes": bool(homes["room_precision"] >= 0.9 and homes["room_recall"] >= 0.9),
            "doors P/R >= 0.9, homes": bool(homes["door_precision"] >= 0.9 and homes["door_recall"] >= 0.9),
            f"rooms under {SMALL_ROOM_AREA:g} m^2 recall >= 0.8, homes":
                bool(figures.get("homes_small_room_recall", 0) >= 0.8),
            "no region outside the house, homes": figures.get("homes_regions_outside", 1) == 0,
        })
    payload = dict(figures)
    payload["source"] = source
    payload["targets_met"] = targets
    payload["room_type_accuracy_by_region"] = {
        set_name: {t: {"correct": c, "matched": n, "accuracy": round(c / n, 4)} for t, (c, n) in acc.items()}
        for set_name, acc in by_region.items()}
    payload["notes"] = {
        "rooms": "Hungarian matching at IoU >= 0.5 on the occupancy grid; 'merged' (the headline and the "
                 "targets) merges ground-truth rooms joined by openings (open plan, no wall); *_as_given does not.",
        "doors": "entrances of kind 'door' vs ground-truth doors of kind 'door' between two rooms (not to the "
                 "outside, not inside one merged room), one-to-one within 0.5 m.",
        "room types": "accuracy over matched (merged) rooms. room_type_accuracy: typed from the image tower's "
                      "tracks of the recording (the system's own input); *_oracle_objects: ground-truth "
                      "categories of the objects the map observed (an upper bound for the typing rule); "
                      "*_no_objects: region shape and size only.",
        "outside": "*_regions_outside: predicted regions with less than half of their cells inside the house's "
                   "rooms (free space seen through an exterior door or a window made a room); 0 is right.",
        "small rooms": f"merged ground-truth rooms under {SMALL_ROOM_AREA:g} m^2 (closets, pantries, toilets): "
                       "their recall, *_small_room_recall, out of *_small_rooms (absent where a suite has none).",
        "homes": "the realistic homes (lognav.scenes.homes, seeds of the split: evaluation or tuning): closets, en-suites, "
                 "open plan, L-shaped and rotated rooms; their room types are MP3D's region types, of which the "
                 "graph's typing knows only the seven of lognav.categories.ROOM_TYPES (the others cannot be "
                 "typed right: see room_type_accuracy_by_region).",
        "tuning": "segmentation and room-type rules are tuned on lognav.seeds.TUNE_HOUSE_SEEDS houses and the "
                  "ProcTHOR tuning houses (data/procthor_tune: ProcTHOR's generator, the shipped houses' room spec, "
                  "their own seeds); rules changed before that set existed were chosen looking at the ten shipped "
                  "houses (see the issue notes), which makes their figures from then optimistic.",
    }
    payload["houses"] = rows
    payload["provenance"] = provenance(
        config={"split": split, "source": source, "n_poses": n_poses, "width": width, "height": height, "n_procthor": n_procthor,
                "room_iou": ROOM_IOU, "door_distance_m": DOOR_DISTANCE},
        seeds={"procedural_houses": [int(s) for s in seeds], "homes": [int(s) for s in home_seeds],
               "observe_seed": seed},
        durations={"total": round(time.perf_counter() - t_start, 2),
                   "extract_mean": round(figures["extract_time_mean_s"], 3)},
    )
    write_json(Path(out_dir) / ("topology_tune.json" if tune else "topology.json"), payload)
    return figures


def main(argv=None) -> int:
    """``python -m lognav.bench.topology [--source record|explore|scan] [--out-dir DIR]``."""
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", default="paper_results/bench")
    parser.add_argument("--source", choices=["record", "explore", "scan"], default="record")
    parser.add_argument("--n-procthor", type=int, default=10)
    parser.add_argument("--graphs-dir", default=None)
    args = parser.parse_args(argv)
    figures = run(out_dir=args.out_dir, source=args.source, n_procthor=args.n_procthor, graphs_dir=args.graphs_dir)
    width = max(len(k) for k in figures)
    for key, value in figures.items():
        print(f"{key:<{width}}  {value}")
    print(f"-> {Path(args.out_dir) / 'topology.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
