"""``lognav bench mapping``: cost of each mapping stage for houses of 4, 8 and 16 rooms.

Both generators: the ``rows`` houses (figures ``rooms<n>_*``, as before) and the realistic
``homes`` (``homes_rooms<n>_*``: closets, en-suites, open plan; more small rooms per square metre).

Per house: exploration (frontier policy, rendering and live occupancy), occupancy integration of
the recording alone, graph extraction, field training and query latency over 100k points, so the
growth of cost with house size can be read off. Figures go to ``paper_results/bench/mapping.json``
(flat ``figure -> number`` plus provenance). Caches are bypassed so every stage is really run.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from ..encoders import load_encoder
from ..explore.frontier import ExplorationConfig, explore
from ..io.recording import read_recording
from ..memory.mapping import MappingConfig, build_map
from ..memory.occupancy import OccupancyMap
from ..memory.query import GoalQuery
from ..memory.topology import build_topology
from ..provenance import provenance, write_json
from ..scenes.generators import generate
from ..scenes.procedural import generate_house
from ..seeds import EVAL_HOUSE_SEEDS

ROOM_COUNTS = (4, 8, 16)


def run(out_dir="paper_results/bench", room_counts=ROOM_COUNTS, seed: int = EVAL_HOUSE_SEEDS[20], width: int = 320,
        height: int = 240, field_seconds: float | None = None, n_query_points: int = 100_000, progress: bool = True,
        generators=("rows", "homes")) -> dict:
    """Measure and write the mapping benchmark; returns the figures.

    ``generators``: ``rows`` (figures ``rooms<n>_*``) and/or ``homes`` (``homes_rooms<n>_*``), each
    with houses of ``room_counts`` rooms, seeds ``seed``, ``seed + 1``, ...
    """
    unknown = sorted(set(generators) - {"rows", "homes"})
    if unknown:
        raise ValueError(f"generators must be 'rows' and/or 'homes', got {unknown}")
    from dataclasses import replace


    encoder = load_encoder()
    mapping = MappingConfig()
    if field_seconds is not None:
        mapping = replace(mapping, field=replace(mapping.field, max_seconds=field_seconds))
    figures, details = {}, {}
    t_start = time.perf_counter()
    houses = [(gen, k, n_rooms) for gen in generators for k, n_rooms in enumerate(room_counts)]
    for gen, k, n_rooms in houses:
        scene = generate_house(seed + k, n_rooms=n_rooms) if gen == "rows" else generate(seed + k, gen, n_rooms=n_rooms)
        tag = f"rooms{n_rooms}" if gen == "rows" else f"{gen}_rooms{n_rooms}"
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            result = explore(scene, ExplorationConfig(width=width, height=height), recording_dir=Path(tmp) / "rec",
                             seed=0, progress=progress)
            t_explore = time.perf_counter() - t0
            rec = read_recording(Path(tmp) / "rec")
            frames = [rec.frame(i) for i in range(len(rec))]
            t0 = time.perf_counter()
            occ = OccupancyMap(mapping.occupancy)
            for f in frames:
                occ.integrate(f.depth, rec.intrinsics, f.world_T_cam)
            t_occ = time.perf_counter() - t0
            t0 = time.perf_counter()
            build_topology(occ)
            t_graph = time.perf_counter() - t0
            bundle = build_map(rec, encoder, mapping, progress=progress)
        rng = np.random.default_rng(0)
        bundle.points = bundle.points[rng.choice(len(bundle.points), n_query_points, replace=len(bundle.points) < n_query_points)]
        t0 = time.perf_counter()
        query = GoalQuery(bundle, encoder)
        t_embed = time.perf_counter() - t0
        t0 = time.perf_counter()
        for goal in ("chair", "the bed in the bedroom", "tv"):
            query.text(goal)
        t_query = (time.perf_counter() - t0) / 3
        figures.update({
            f"{tag}_floor_area_m2": scene.floor_area,
            f"{tag}_explore_s": t_explore, f"{tag}_explore_frames": result.n_frames,
            f"{tag}_explore_path_m": result.path_length, f"{tag}_coverage": result.coverage,
            f"{tag}_occupancy_s": t_occ, f"{tag}_occupancy_ms_per_frame": 1000 * t_occ / max(len(frames), 1),
            f"{tag}_graph_s": t_graph, f"{tag}_field_train_s": bundle.metadata["durations_s"]["field"],
            f"{tag}_field_steps": bundle.metadata["field_log"]["steps"],
            f"{tag}_map_total_s": bundle.metadata["durations_s"]["total"],
            f"{tag}_query_embed_100k_s": t_embed, f"{tag}_query_text_s": t_query,
        })
        details[tag] = {"scene": scene.name, "durations_s": bundle.metadata["durations_s"]}
    figures = {k: round(float(v), 4) for k, v in figures.items()}
    payload = dict(figures)
    payload["details"] = details
    payload["provenance"] = provenance(
        config={"room_counts": list(room_counts), "generators": list(generators), "width": width, "height": height, "n_query_points": n_query_points,
                "field_max_seconds": mapping.field.max_seconds},
        seeds={"houses": [seed + k for k in range(len(room_counts))]},
        durations={"total": round(time.perf_counter() - t_start, 1)})
    write_json(Path(out_dir) / "mapping.json", payload)
    return figures
