"""Generate the ProcTHOR tuning houses (``data/procthor_tune/``) with ProcTHOR's own generator.

The ten shipped ProcTHOR houses (``data/procthor/``) are evaluation houses; the rules that read
their structure need houses of the same generator to be chosen on. This script draws them with
``procthor`` 0.0.1.dev2 (PyPI, Apache-2.0), the room spec of the shipped houses (``4-room``), one
seed per house, and writes them in the shipped houses' schema (1.0.0).

It is not part of the package's environment (``procthor`` imports ``ai2thor``, whose simulator is
a Unity binary fetched from the network); run it in a virtual environment of its own::

    python3 -m venv /tmp/procthor-gen
    /tmp/procthor-gen/bin/pip install -r scripts/procthor_tune.requirements.txt
    /tmp/procthor-gen/bin/python scripts/generate_procthor_tune.py --seeds 1000-1085,1087-1095

Stand-ins, written into ``data/procthor_tune/SOURCE.md``: the generator asks the AI2-THOR
simulator for the meshes of furniture groups to test them for collision; here each asset is its
bounding box from ProcTHOR's asset database. Small objects (on tables and shelves) need the
simulator's object metadata and are not drawn. The houses' structure (rooms, walls, doors,
windows) and floor and wall furniture are the generator's own.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _parse_seeds(text: str) -> list[int]:
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += range(int(a), int(b) + 1)
        else:
            out.append(int(part))
    return out


class _Event:
    def __init__(self, metadata=None):
        self.metadata = metadata or {"objects": [], "actionReturn": None}

    def __bool__(self):
        return True


class BoxController:
    """Answers the generator's few simulator calls from the asset database's bounding boxes."""

    def __init__(self, asset_database):
        self.assets = asset_database
        self.spawned = {}
        self.last_event = _Event()

    def reset(self, *args, **kwargs):
        self.spawned = {}
        return _Event()

    def step(self, action=None, **kwargs):
        if action == "SpawnAsset":
            self.spawned[kwargs["generatedId"]] = kwargs
        elif action == "GetInSceneAssetGeometry":
            return _Event({"actionReturn": [self._box(self.spawned[kwargs["objectId"]])], "objects": []})
        return _Event()

    def _box(self, spawned) -> dict:
        import numpy as np
        import trimesh

        bb = self.assets[spawned["assetId"]]["boundingBox"]
        half = np.array([bb["x"], bb["y"], bb["z"]]) / 2
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        corners[:, 1] += half[1]  # THOR positions objects by the bottom of their box
        t = np.radians(spawned["rotation"]["y"])
        rot = np.array([[np.cos(t), 0, np.sin(t)], [0, 1, 0], [-np.sin(t), 0, np.cos(t)]])
        p = spawned["position"]
        hull = trimesh.convex.convex_hull(corners @ rot.T + np.array([p["x"], p["y"], p["z"]]))
        return {"vertices": [dict(x=float(v[0]), y=float(v[1]), z=float(v[2])) for v in hull.vertices],
                "triangles": hull.faces.reshape(-1).tolist()}


def upgrade_schema(house: dict, object_types: dict) -> dict:
    """Schema 0.0.1 (this generator) -> 1.0.0 (the shipped houses): openings carry ``holePolygon``
    (the bounding box's two corners, along the wall [m]) and ``assetPosition`` (its centre); object
    ids ``<room>|<n>`` become ``<objectType>|<room>|<n>`` (``object_types``: assetId -> objectType)."""

    def rename(objects):
        for obj in objects:
            obj["id"] = f"{object_types[obj['assetId']]}|{obj['id']}"
            rename(obj.get("children", []))

    rename(house.get("objects", []))
    for opening in [*house.get("doors", []), *house.get("windows", [])]:
        box = opening.pop("boundingBox")
        offset = opening.pop("assetOffset", {"x": 0.0, "y": 0.0, "z": 0.0})
        lo, hi = box["min"], box["max"]
        opening["holePolygon"] = [dict(lo), dict(hi)]
        opening["assetPosition"] = {"x": (lo["x"] + hi["x"]) / 2 + offset["x"],
                                    "y": (lo["y"] + hi["y"]) / 2 + offset["y"], "z": 0.0}
    house["metadata"]["schema"] = "1.0.0"
    return house


def generate(seed: int, room_spec: str) -> dict:
    import procthor.generation
    from procthor.databases import _get_asset_id_database
    from procthor.generation import PROCTHOR10K_ROOM_SPEC_SAMPLER, HouseGenerator, RoomSpecSampler

    # sample() draws from its sampler and ignores ``room_spec``: a sampler of the one spec
    only = RoomSpecSampler([PROCTHOR10K_ROOM_SPEC_SAMPLER[room_spec]])
    from procthor.utils.types import LeafRoom, MetaRoom

    # the floor plan grows rooms drawn from a set of room objects: hashed by address, its order
    # (and so the house) changed from run to run; by room id it is the same every run
    for cls in (LeafRoom, MetaRoom):
        cls.__hash__ = lambda self: hash(self.room_id)
    # small objects need the simulator's object metadata (see the module's docstring)
    procthor.generation.add_small_objects = lambda **kwargs: None
    generator = HouseGenerator(split="train", seed=seed, room_spec_sampler=only,
                               controller=BoxController(_get_asset_id_database()))
    house, _ = generator.sample()
    assets = _get_asset_id_database()
    return upgrade_schema(house.data, {k: v["objectType"] for k, v in assets.items()})


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", default="1000-1085,1087-1095", help="seeds, e.g. 1000-1047 or 1,5,9")
    parser.add_argument("--room-spec", default="4-room", help="ProcTHOR-10k room spec id")
    parser.add_argument("--out", default=str(ROOT / "data" / "procthor_tune"))
    args = parser.parse_args(argv)
    if os.environ.get("PYTHONHASHSEED") != "0":  # set iteration order enters the draws
        os.execve(sys.executable, [sys.executable, *sys.argv], {**os.environ, "PYTHONHASHSEED": "0"})
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for seed in _parse_seeds(args.seeds):
        path = out / f"house_{seed}.json"
        if path.exists():
            print(f"{path.name}: exists (skipped)")
            continue
        house = generate(seed, args.room_spec)
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(house, indent=1, sort_keys=True))
        tmp.replace(path)
        rooms = [r["roomType"] for r in house["rooms"]]
        print(f"{path.name}: {len(rooms)} rooms {rooms}, {len(house['doors'])} doors, {len(house['objects'])} objects")
    return 0


if __name__ == "__main__":
    sys.exit(main())
