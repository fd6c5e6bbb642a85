"""Learned local planner, iPlanner-style: live depth + the next waypoint -> a short local path.

The network (:class:`LocalPlannerNet`) reads one depth image at the planner's resolution and the
goal in the robot frame, and returns ``k`` keypoints of a local path in the robot frame and a
collision probability ("fear"). It is trained by imperative learning
(:mod:`lognav.planning.train_local`): no expert paths, the loss is the path's cost on a
differentiable cost map built from the robot's own depth, plus motion and goal terms and the fear
loss, as in iPlanner (Yang et al., RSS 2023). Design as in iPlanner's public code (a strided conv
depth encoder, the goal through a linear layer tiled over the feature map, a conv + fc decoder to
keypoints and fear), smaller because our depth images are smaller. One difference, stated: the
keypoints are predicted as offsets from evenly spaced points on the straight line to the goal, so
an untrained network already heads for the goal.

Frames: robot frame ``x`` forward, ``y`` left, metres, origin at the robot's centre on the floor.
The camera looks along the robot's ``x``.

Usage::

    planner = LocalPlanner.load()                    # the weights shipped in data/
    plan = planner.plan(depth, goal_robot)           # depth (h, w) [m], goal (2,) robot frame [m]
    plan.path                                        # (m, 2) dense waypoints, robot frame [m]
"""

from __future__ import annotations

import copy
import json
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import torch
from torch import nn

from ..errors import LognavError, UsageError

WEIGHTS_PATH = Path(__file__).resolve().parents[2] / "data" / "local_planner.pt"
"""Where the trained weights ship (:mod:`lognav.planning.train_local` writes them)."""


class PlannerWeightsError(LognavError, FileNotFoundError):
    """The local planner's weights are missing or do not fit the network."""


@dataclass(frozen=True)
class LocalPlannerConfig:
    """The network's shape and its inputs."""

    depth_height: int = 60
    """Depth image rows the network reads [px] (the camera renders at this size for planning)."""
    depth_width: int = 80
    """Depth image columns [px]."""
    max_depth: float = 5.0
    """Depth is divided by this; 0 stays 0 (invalid: too near, too far or nothing) [m]."""
    n_keypoints: int = 5
    """Keypoints of the local path (iPlanner: 5)."""
    max_goal_distance: float = 4.0
    """A goal farther than this is pulled in along its direction before planning [m]."""
    min_goal_distance: float = 0.0
    """0 (the default, as iPlanner): every goal is planned as given. Set to the nearest goal of
    training (1.0, :class:`~lognav.planning.train_local.LocalTrainConfig` ``goal_range``) [m], a
    nearer goal is planned as one that far on its bearing and the path is cut where it passes
    nearest the real goal, then ended there: nearer goals are outside what the network saw, and it
    can loop in place before them. Measured on TUNE houses 9006-9013 with the weights before the
    DAgger round (400 problems, driven in closed loop as ``lognav bench planner`` does): reached
    0.9125 -> 0.9175, collision-free 0.935 -> 0.9375. Not the default yet: the navigation tables
    were made without it."""
    spacing: float = 0.1
    """Spacing of the dense path [m] (iPlanner: 0.1 m)."""
    channels: tuple = (16, 32, 48, 64)
    """Channels of the four strided conv blocks of the depth encoder."""
    goal_features: int = 16
    """Width of the goal embedding tiled over the feature map (iPlanner: Linear(3 -> 16))."""


class LocalPlannerNet(nn.Module):
    """Depth (b, 1, h, w) [normalised] + goal (b, 2) robot frame [m] -> keypoints (b, k, 2) [m], fear logit (b,)."""

    def __init__(self, config: LocalPlannerConfig | None = None):
        super().__init__()
        self.config = cfg = config or LocalPlannerConfig()
        layers, c_in = [], 1
        for c in cfg.channels:
            layers += [nn.Conv2d(c_in, c, 3, stride=2, padding=1), nn.BatchNorm2d(c), nn.ReLU(inplace=True)]
            c_in = c
        self.encoder = nn.Sequential(*layers)
        self.goal = nn.Linear(3, cfg.goal_features)
        self.decoder = nn.Sequential(nn.Conv2d(c_in + cfg.goal_features, 64, 3, padding=1), nn.ReLU(inplace=True),
                                     nn.AdaptiveAvgPool2d((2, 3)), nn.Flatten())
        self.head = nn.Sequential(nn.Linear(64 * 6 + 3, 128), nn.ReLU(inplace=True))
        self.keypoints = nn.Linear(128, cfg.n_keypoints * 2)
        self.fear = nn.Linear(128, 1)
        nn.init.zeros_(self.keypoints.weight)
        nn.init.zeros_(self.keypoints.bias)
        self.register_buffer("fractions", torch.linspace(1.0 / cfg.n_keypoints, 1.0, cfg.n_keypoints))

    def goal_input(self, goal: torch.Tensor) -> torch.Tensor:
        """(b, 3): goal direction (unit x, y) and distance / max_goal_distance."""
        dist = goal.norm(dim=1, keepdim=True).clamp_min(1e-6)
        return torch.cat([goal / dist, dist / self.config.max_goal_distance], 1)

    def forward(self, depth: torch.Tensor, goal: torch.Tensor):
        feat = self.encoder(depth)
        g_in = self.goal_input(goal)
        g = self.goal(g_in)[:, :, None, None].expand(-1, -1, feat.shape[2], feat.shape[3])
        h = self.head(torch.cat([self.decoder(torch.cat([feat, g], 1)), g_in], 1))
        offsets = self.keypoints(h).view(-1, self.config.n_keypoints, 2)
        keypoints = self.fractions[None, :, None] * goal[:, None, :] + offsets
        return keypoints, self.fear(h).squeeze(1)


def normalise_depth(depth: np.ndarray, config: LocalPlannerConfig) -> np.ndarray:
    """(h, w) float32 in [0, 1]: depth / max_depth, invalid (0) kept 0, resized by nearest if needed."""
    depth = np.asarray(depth, np.float32)
    h, w = config.depth_height, config.depth_width
    if depth.shape != (h, w):
        rows = (np.arange(h) * depth.shape[0] / h).astype(int)
        cols = (np.arange(w) * depth.shape[1] / w).astype(int)
        depth = depth[rows][:, cols]
    return np.clip(depth / config.max_depth, 0.0, 1.0)


def clamp_goal(goal_robot, max_distance: float) -> np.ndarray:
    """(2,) float [m]: the goal, pulled in to ``max_distance`` along its direction if farther."""
    goal = np.asarray(goal_robot, float).reshape(2)
    d = float(np.linalg.norm(goal))
    return goal * (max_distance / d) if d > max_distance else goal


def densify(keypoints, spacing: float) -> np.ndarray:
    """(m, 2) float: the polyline origin -> keypoints resampled every ``spacing`` [m] (end included).

    iPlanner fits a cubic spline through the origin and the keypoints; a polyline keeps the
    executed path identical to the one the training loss scored (:func:`path_samples`).
    """
    pts = np.vstack([np.zeros(2), np.asarray(keypoints, float).reshape(-1, 2)])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    if s[-1] < 1e-9:
        return pts[-1:].copy()
    t = np.r_[np.arange(spacing, s[-1], spacing), s[-1]]
    return np.stack([np.interp(t, s, pts[:, 0]), np.interp(t, s, pts[:, 1])], 1)


def path_samples(keypoints: torch.Tensor, per_segment: int = 8) -> torch.Tensor:
    """(b, k * per_segment, 2): points along the polyline origin -> keypoints (differentiable)."""
    b, k, _ = keypoints.shape
    pts = torch.cat([keypoints.new_zeros(b, 1, 2), keypoints], 1)
    t = torch.arange(1, per_segment + 1, dtype=keypoints.dtype, device=keypoints.device) / per_segment
    a, z = pts[:, :-1, None, :], pts[:, 1:, None, :]
    return (a + (z - a) * t[None, None, :, None]).reshape(b, k * per_segment, 2)


@dataclass
class LocalPlan:
    """One planner call.

    Attributes
    ----------
    keypoints : (k, 2) float, robot frame [m]
    path : (m, 2) float, robot frame [m], dense at ``spacing``
    fear : float in [0, 1], the predicted collision probability
    goal : (2,) float, robot frame [m], the (clamped) goal planned to
    seconds : float, wall time of the call
    """

    keypoints: np.ndarray
    path: np.ndarray
    fear: float
    goal: np.ndarray
    seconds: float = 0.0


@dataclass
class LocalPlanner:
    """The trained network with its pre- and post-processing; one depth frame per call.

    Use :meth:`load` for the shipped weights.
    """

    net: LocalPlannerNet
    metadata: dict = field(default_factory=dict)

    @property
    def config(self) -> LocalPlannerConfig:
        return self.net.config

    @classmethod
    def load(cls, path=None) -> "LocalPlanner":
        """Load weights written by :func:`lognav.planning.train_local.train_local_planner`.

        Raises
        ------
        PlannerWeightsError
            If the file is missing or its tensors do not fit the network.
        """
        path = Path(path or WEIGHTS_PATH)
        if not path.exists():
            raise PlannerWeightsError(f"local planner weights not found at {path}; train them with "
                                      "`lognav train planner` (about 10 minutes on 2 cores)")
        blob = torch.load(path, map_location="cpu", weights_only=False)
        try:
            cfg = LocalPlannerConfig(**{**blob["config"], "channels": tuple(blob["config"]["channels"])})
            net = LocalPlannerNet(cfg)
            net.load_state_dict(blob["state_dict"])
        except (KeyError, TypeError, RuntimeError) as exc:
            raise PlannerWeightsError(f"{path}: not local planner weights of this version ({exc}); retrain with "
                                      "`lognav train planner`") from exc
        net.eval()
        return cls(net, blob.get("metadata", {}))

    INFERENCE_FIELDS = ("max_goal_distance", "min_goal_distance", "spacing")
    """Config fields that change how the trained network is used, not its weights' shape."""

    def with_inference(self, **changes) -> "LocalPlanner":
        """The same weights used with other inference settings (e.g. ``min_goal_distance=1.0``,
        the registry's ``near_goal_rule``); this planner is left as it is.

        Raises
        ------
        UsageError
            If a field is not one of :attr:`INFERENCE_FIELDS` (the others fix the weights' shape).
        """
        shape = sorted(set(changes) - set(self.INFERENCE_FIELDS))
        if shape:
            raise UsageError(f"with_inference() cannot change {', '.join(shape)}: they fix the shape of the trained "
                             f"weights (retrain with `lognav train planner`); it changes only "
                             f"{', '.join(self.INFERENCE_FIELDS)}")
        net = copy.copy(self.net)  # shares the weights; only the config differs
        net.config = replace(self.config, **changes)
        return LocalPlanner(net, dict(self.metadata, inference=changes))

    def save(self, path, metadata: dict | None = None) -> Path:
        """Write the weights atomically with their config and ``metadata`` (training provenance)."""
        import io

        from ..io.atomic import atomic_write_bytes

        buf = io.BytesIO()
        torch.save({"config": asdict(self.config), "state_dict": self.net.state_dict(),
                    "metadata": json.loads(json.dumps(metadata or self.metadata, default=str))}, buf)
        atomic_write_bytes(Path(path), buf.getvalue())
        return Path(path)

    @torch.no_grad()
    def plan(self, depth: np.ndarray, goal_robot) -> LocalPlan:
        """Plan towards ``goal_robot`` on one depth frame.

        Parameters
        ----------
        depth : (h, w) float [m], 0 = invalid; resized to the network's input if needed
        goal_robot : (2,) float, robot frame [m]; pulled in to ``max_goal_distance``
        """
        t0 = time.perf_counter()
        cfg = self.config
        goal = clamp_goal(goal_robot, cfg.max_goal_distance)
        dist = float(np.linalg.norm(goal))
        near = 1e-6 < dist < cfg.min_goal_distance
        asked = goal * (cfg.min_goal_distance / dist) if near else goal
        d = torch.from_numpy(normalise_depth(depth, cfg))[None, None]
        kp, fear = self.net(d, torch.tensor(asked, dtype=torch.float32)[None])
        kp = kp[0].numpy().astype(float)
        path = densify(kp, cfg.spacing)
        if near:  # a goal nearer than any in training: the farther one's path, up to where it passes the goal
            nearest = int(np.argmin(np.linalg.norm(path - goal, axis=1)))
            path = np.vstack([path[:nearest + 1], goal])
        return LocalPlan(kp, path, float(torch.sigmoid(fear[0])), goal, time.perf_counter() - t0)


def robot_to_world(points_robot, pose_xy, yaw: float) -> np.ndarray:
    """(n, 2) float, world frame [m], of robot-frame points ``points_robot`` (n, 2) [m]."""
    c, s = np.cos(yaw), np.sin(yaw)
    p = np.asarray(points_robot, float).reshape(-1, 2)
    return np.asarray(pose_xy, float)[:2] + p @ np.array([[c, s], [-s, c]])


def world_to_robot(points_world, pose_xy, yaw: float) -> np.ndarray:
    """(n, 2) float, robot frame [m], of world points ``points_world`` (n, 2) [m]."""
    c, s = np.cos(yaw), np.sin(yaw)
    d = np.asarray(points_world, float).reshape(-1, 2) - np.asarray(pose_xy, float)[:2]
    return d @ np.array([[c, -s], [s, c]])
