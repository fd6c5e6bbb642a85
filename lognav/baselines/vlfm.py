"""VLFM: a value map of image-text similarity over the top-down map; go to the frontier of highest value.

Yokoyama, Ha, Zhao, Batra, Wang, Ding: "VLFM: Vision-Language Frontier Maps for Zero-Shot Semantic
Navigation", ICRA 2024 (arXiv 2312.03275).

Core idea: frontiers from an occupancy map built from depth; every frame, BLIP-2's image-text
similarity of the view and "Seems like there is a <target> ahead." is painted into a top-down
value map over the cells the camera sees, each weighted by a view confidence that falls off from
the optical axis (cos^2 of the angle, scaled to the half field of view) and fused with what the
cell held (confidence-weighted average); the frontier of highest value is the next goal; once a
detector (YOLOv7, Grounding DINO with MobileSAM) sees the target, a learned PointNav policy drives
to it. No map across tasks.

What differs here
-----------------
* The value of a frame: our towers in place of BLIP-2: the highest cosine between the goal text
  and the crops of the segments in view (CoW's crops, embedded once), 0 for a view of bare walls
  and floor. The frame's value is painted over the cells in its view cone up to the depth each
  image column sees, with VLFM's confidence and fusion rules.
* Detection, stop and approach: CoW's (:mod:`lognav.baselines.cow`); the learned PointNav policy:
  the explorer's grid paths.
* The frontier chosen minimises travel minus ``value_weight`` times its value (the value map's
  highest value within ``frontier_radius`` of its target point); a large weight is VLFM's "highest
  value first".
* Parameters (:class:`VlfmConfig`) chosen on TUNE houses (:mod:`lognav.baselines.tuning`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import HouseContext
from .params import tuned_config
from .semantic_frontier import SemanticFrontierConfig, SemanticFrontierPolicy

NAME = "vlfm"
TASKS = ("objectnav", "instancenav_text")
PRIOR_MAP = False
SUMMARY = "VLFM (Yokoyama et al., ICRA 2024): a value map of image-text similarity, the frontier of highest value"


@dataclass(frozen=True)
class VlfmConfig(SemanticFrontierConfig):
    """VLFM's parameters (CoW's detector and approach, the value map, the frontier weighting)."""

    value_weight: float = 20.0
    """Travel [m] a frontier's full value (cosine 1.0) is worth; cosines of our tower span about 0-0.3."""
    frontier_radius: float = 0.5
    """A frontier's value is the highest value map cell within this distance of its target [m]."""
    value_range: float = 5.0
    """Cells farther than this from the camera [m] are not painted (the depth camera's range)."""


class VlfmPolicy(SemanticFrontierPolicy):
    """VLFM as a :class:`~lognav.baselines.NavigationPolicy`; :attr:`value` and :attr:`confidence`
    are its value map, cell-aligned with the live occupancy map (re-aligned as that grows)."""

    config_class = VlfmConfig

    def _new_episode(self) -> None:
        super()._new_episode()
        self.value = np.zeros((0, 0))
        self.confidence = np.zeros((0, 0))
        self._origin = None
        self._pending: list = []  # frames seen but not painted yet (the explorer folds them into its map after)

    def set_goal(self, goal) -> None:
        super().set_goal(goal)
        self._goal_text = self._goal_embeddings[0]

    def _aligned(self) -> None:
        """Grow the value map with the occupancy map, keeping every cell where it was in the world."""
        occ = self.occ
        if self._origin is not None and self.value.shape == occ.shape and np.allclose(self._origin, occ.origin):
            return
        value, conf = np.zeros(occ.shape), np.zeros(occ.shape)
        if self._origin is not None and self.value.size:
            dc, dr = np.round((self._origin - occ.origin) / occ.resolution).astype(int)  # origin is (x, y)
            h, w = self.value.shape
            value[dr:dr + h, dc:dc + w] = self.value
            conf[dr:dr + h, dc:dc + w] = self.confidence
        self.value, self.confidence, self._origin = value, conf, np.array(occ.origin, float)

    def observe(self, obs, segments, embeddings, p_world, valid) -> None:
        super().observe(obs, segments, embeddings, p_world, valid)
        frame_value = float(max(0.0, (embeddings @ self._goal_text).max())) if len(segments) else 0.0
        # painted once the explorer has grown its map over this view (it integrates after observing)
        self._pending.append((obs, frame_value))

    def _flush(self) -> None:
        self._aligned()
        for obs, frame_value in self._pending:
            self._paint(obs, frame_value)
        self._pending = []

    def _paint(self, obs, frame_value: float) -> None:
        """Fuse one frame's value into the cells its view cone sees (VLFM's confidence rules)."""
        occ, K = self.occ, obs.intrinsics
        cam_xy = obs.world_T_cam[:2, 3]
        forward = obs.world_T_cam[:3, 2]
        yaw = float(np.arctan2(forward[1], forward[0]))
        half_fov = float(np.arctan2(K[0, 2], K[0, 0]))
        # how far each image column sees: the nearest valid depth in its middle band, along the ray
        h, w = obs.depth.shape
        band = obs.depth[h // 3: 2 * h // 3]
        seen = np.where(band > 0, band, np.inf).min(axis=0)
        seen = np.where(np.isfinite(seen), seen, self.cow.value_range)
        rc = occ.to_cells(cam_xy[None])[0]
        reach = int(np.ceil(self.cow.value_range / occ.resolution))
        r0, r1 = max(rc[0] - reach, 0), min(rc[0] + reach + 1, occ.shape[0])
        c0, c1 = max(rc[1] - reach, 0), min(rc[1] + reach + 1, occ.shape[1])
        if r0 >= r1 or c0 >= c1:
            return
        rr, cc = np.mgrid[r0:r1, c0:c1]
        xy = occ.to_world(np.stack([rr.ravel(), cc.ravel()], axis=1)).reshape(rr.shape + (2,))
        d = xy - cam_xy
        dist = np.hypot(d[..., 0], d[..., 1])
        bearing = (np.arctan2(d[..., 1], d[..., 0]) - yaw + np.pi) % (2 * np.pi) - np.pi
        inside = (np.abs(bearing) < half_fov) & (dist <= self.cow.value_range)
        # image column of each bearing (u grows to the right: negative bearing, the camera's +x)
        u = np.clip((K[0, 2] - K[0, 0] * np.tan(np.clip(bearing, -half_fov, half_fov))).astype(int), 0, w - 1)
        inside &= dist * np.cos(bearing) <= seen[u]  # z-depth of the cell against what the column sees
        c_new = np.where(inside, np.cos(bearing / half_fov * np.pi / 2) ** 2, 0.0)
        v_old, c_old = self.value[r0:r1, c0:c1], self.confidence[r0:r1, c0:c1]
        total = c_old + c_new
        with np.errstate(invalid="ignore", divide="ignore"):
            fused_v = np.where(total > 0, (c_old * v_old + c_new * frame_value) / total, v_old)
            fused_c = np.where(total > 0, (c_old ** 2 + c_new ** 2) / total, c_old)
        self.value[r0:r1, c0:c1], self.confidence[r0:r1, c0:c1] = fused_v, fused_c

    def frontier_value(self, goal) -> float:
        self._flush()
        occ = self.occ
        rc = occ.to_cells(np.asarray(goal.target_xy, float)[None])[0]
        k = int(np.ceil(self.cow.frontier_radius / occ.resolution))
        r0, c0 = max(rc[0] - k, 0), max(rc[1] - k, 0)
        patch = self.value[r0:rc[0] + k + 1, c0:rc[1] + k + 1]
        return float(patch.max()) if patch.size else 0.0


def make(context: HouseContext) -> VlfmPolicy:
    """The registry's factory (``context.config``: a :class:`VlfmConfig` or None)."""
    return VlfmPolicy(context.encoder, context.camera, context.config or tuned_config(NAME, VlfmConfig))


__all__ = ["VlfmConfig", "VlfmPolicy", "make"]
