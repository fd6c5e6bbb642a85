"""Training the local planner by imperative learning (iPlanner, Yang et al., RSS 2023).

Command: ``lognav train planner`` writes ``data/local_planner.pt`` and ``data/local_planner_log.json``.

No expert paths: the network's path is scored directly on a differentiable cost map, and the
gradient of that score trains it. Per house of :data:`~lognav.seeds.TRAIN_HOUSE_SEEDS`:

1. **Survey** (:func:`survey_map`): the robot's camera takes depth frames at sampled places and
   headings; they are fused into an occupancy map (:class:`~lognav.memory.occupancy.OccupancyMap`).
   The cost map comes from that depth only, never from the scene's geometry.
2. **Cost**: the signed distance ``sd`` [m] to the nearest cell that is not observed free
   (positive in free space, negative inside obstacles and unknown space), and
   ``cost = relu(cost_radius - sd) / cost_radius`` (0 farther than ``cost_radius`` from anything,
   1 on a surface, growing inside). iPlanner inflates obstacle points with a Gaussian and takes a
   distance transform; a signed distance gives the same ridge with a gradient inside obstacles.
3. **Samples** (:func:`make_samples`): a robot pose on the surveyed traversable space, the depth
   frame it sees at the planner's resolution, a goal 1-4 m ahead within +-50 deg, kept only where a
   path through the surveyed traversable space exists that is at most ``detour`` times the
   straight distance (a local problem), and the cost map resampled into the robot frame.

4. **On-policy rounds** (``dagger_rounds``, :func:`on_policy_samples`; one in the shipped weights):
   the trained network drives local problems of the same houses in closed loop on live depth
   (:mod:`~lognav.planning.closed_loop`); the states it passes through, the ones just before it
   brushes an obstacle among them, become samples of the same kind (their frame, their goal, the
   survey's cost patch around them), and the network is trained again from scratch on all samples.
   The loss needs no expert, so these states are labelled as the sampled ones are (DAgger, Ross et
   al., AISTATS 2011, with the cost map in place of the expert).

Loss per sample (path = the polyline origin -> keypoints, sampled densely, :func:`path_samples`)::

    obstacle_weight * mean(cost(path)) + motion_weight * (length(path) / |goal| - 1)
      + goal_weight * log(|goal - last keypoint| + 1) + fear_weight * BCE(fear, collides)
      + clearance_weight * max(relu(safe_distance - sd(path))) / safe_distance

The last term is not iPlanner's: a mean along the path barely notices a path that brushes a corner
for a few centimetres, and with the mean cost alone 39 % of the paths on the TUNE houses came within
the robot radius of something (on the cost map); the path's worst shortfall from ``safe_distance``
is what a collision depends on.

``collides`` = some path sample lies closer than the robot radius to an obstacle (on the cost
map), the fear head's target. AdamW; the epoch kept is the one with the best validation loss on
:data:`~lognav.seeds.TUNE_HOUSE_SEEDS` houses. Everything is seeded and runs on one thread, so a
rerun reproduces the weights bit for bit.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import torch
from scipy import ndimage
from skimage.graph import MCP_Geometric
from tqdm.auto import tqdm

from ..determinism import torch_threads
from ..embodiment import EMBODIMENT
from ..io.atomic import atomic_write_text
from ..memory.occupancy import FREE, OccupancyConfig, OccupancyMap
from ..provenance import provenance
from ..scenes.navigability import NavGrid
from ..scenes.procedural import generate_house
from ..seeds import TRAIN_HOUSE_SEEDS, TUNE_HOUSE_SEEDS
from ..sim.camera import Camera, CameraConfig, camera_pose
from .classical import SAFETY_MARGIN
from .closed_loop import drive_closed_loop
from .executor import ExecutorConfig
from .local_planner import (
    WEIGHTS_PATH,
    LocalPlanner,
    LocalPlannerConfig,
    LocalPlannerNet,
    normalise_depth,
    path_samples,
    robot_to_world,
)

DEFAULT_LOG = WEIGHTS_PATH.with_name("local_planner_log.json")
MAX_WEIGHTS_BYTES = 5 * 1024 * 1024
"""The shipped weights stay under 5 MB."""


@dataclass(frozen=True)
class LocalTrainConfig:
    """Data and optimisation of the local planner's training (defaults: the shipped weights)."""

    train_houses: int = 48
    """Houses drawn from the start of TRAIN_HOUSE_SEEDS."""
    tune_houses: int = 6
    """Validation houses drawn from the start of TUNE_HOUSE_SEEDS."""
    samples_per_house: int = 400
    """Training samples per house (160 before: 0.78 against 0.805 whole paths collision-free on TUNE
    houses 9006-9013, ``lognav bench planner``'s problems)."""
    survey_places: int = 45
    """Places per house where the survey takes depth frames (8 headings each)."""
    survey_resolution: tuple = (120, 160)
    """Depth image size of the survey frames (rows, cols) [px]."""
    cost_radius: float = 0.5
    """Cost grows from 0 at this distance from an obstacle to 1 on its surface [m]."""
    patch_resolution: float = 0.05
    """Cell of the robot-frame cost patch [m]."""
    patch_extent: tuple = (-1.0, 5.0, -3.0, 3.0)
    """Robot-frame extent of the cost patch ``(x_min, x_max, y_min, y_max)`` [m]."""
    goal_range: tuple = (1.0, 4.0)
    """Distance of sampled goals [m]."""
    goal_bearing_deg: float = 50.0
    """Sampled goals lie within this bearing of the robot's heading [deg]."""
    detour: float = 1.6
    """A goal is kept only if its path on the surveyed map is at most this times the straight line."""
    clearance: float = 0.25
    """Poses and goals keep this distance from surveyed obstacles [m]."""
    epochs: int = 40
    """Passes over the training samples (the best epoch on the TUNE houses is kept)."""
    batch_size: int = 128
    """Samples per step (iPlanner: 128)."""
    lr: float = 1e-3
    """AdamW learning rate, cosine-annealed to 0 over the epochs."""
    weight_decay: float = 1e-4
    """AdamW weight decay."""
    obstacle_weight: float = 4.0
    """Weight of the mean cost along the path."""
    motion_weight: float = 1.0
    """Weight of the path length over the straight distance, less one."""
    goal_weight: float = 3.0
    """Weight of log(|goal - last keypoint| + 1)."""
    fear_weight: float = 0.5
    """Weight of the fear head's binary cross-entropy."""
    clearance_weight: float = 8.0
    """Weight of the path's largest shortfall from ``safe_distance`` (0: iPlanner's loss). On TUNE
    houses 9006-9013 whole paths collision-free 0.61 at 0, 0.77 at 4 (``safe_distance`` 0.25), 0.78
    at 8, 0.77 at 16 (``safe_distance`` 0.35); a squared shortfall averaged along the path instead of its maximum did
    not help (collision share on the cost map 0.40)."""
    safe_distance: float = EMBODIMENT.radius + SAFETY_MARGIN
    """Distance the path should keep from anything not observed free [m]: the robot radius plus
    the margin of the A* baseline's clearance."""
    dagger_rounds: int = 1
    """Rounds of on-policy data (DAgger, Ross et al. 2011, with the imperative loss in place of an
    expert; :func:`on_policy_samples`): after training, the network drives local problems of the
    training houses in closed loop, the states it visits join the samples, and it is trained again
    from scratch on all of them. 0: trained on the sampled poses only. Chosen on TUNE houses
    9006-9013 (400 problems, ``lognav bench planner``): closed loop reached 0.9125 -> 0.955 and
    collision-free 0.935 -> 0.9575 with one round, one-frame paths collision-free 0.805 both."""
    dagger_problems_per_house: int = 20
    """Local problems per training house driven in each on-policy round."""
    dagger_max_steps: int = 40
    """Control steps of one on-policy drive (``lognav bench planner``'s limit)."""
    seed: int = 0
    """Seed of the data (poses, goals, survey) and of the initialisation and batch order."""


def survey_map(scene, grid: NavGrid, rng: np.random.Generator, config: LocalTrainConfig) -> OccupancyMap:
    """Fuse depth frames from sampled places (8 headings each) into an occupancy map."""
    h, w = config.survey_resolution
    camera = Camera(scene, CameraConfig(width=w, height=h))
    occ = OccupancyMap(OccupancyConfig.for_width(w))
    for xy in grid.sample_positions(config.survey_places, rng):
        for yaw in np.arange(8) * np.pi / 4 + rng.uniform(0, np.pi / 4):
            obs = camera.render(camera_pose(xy[0], xy[1], yaw, EMBODIMENT.camera_height))
            occ.integrate(obs.depth, obs.intrinsics, obs.world_T_cam)
    return occ


def signed_distance(occ: OccupancyMap) -> np.ndarray:
    """(rows, cols) float [m]: distance to the nearest not-free cell, negative inside not-free space."""
    free = occ.grid == FREE
    return (ndimage.distance_transform_edt(free) - ndimage.distance_transform_edt(~free)) * occ.resolution


def patch_axes(config: LocalTrainConfig) -> tuple[np.ndarray, np.ndarray]:
    """Robot-frame x (cols) and y (rows) of the cost patch's cell centres [m]."""
    x0, x1, y0, y1 = config.patch_extent
    r = config.patch_resolution
    return np.arange(x0 + r / 2, x1, r), np.arange(y0 + r / 2, y1, r)


def robot_patch(sd: np.ndarray, occ: OccupancyMap, pose, config: LocalTrainConfig) -> np.ndarray:
    """(ny, nx) float32: the signed distance resampled onto the robot-frame patch around ``pose``."""
    xs, ys = patch_axes(config)
    px, py = np.meshgrid(xs, ys)
    c, s = np.cos(pose[2]), np.sin(pose[2])
    wx, wy = pose[0] + c * px - s * py, pose[1] + s * px + c * py
    frac = occ.frame.to_fractional(np.stack([wx, wy], -1))
    return ndimage.map_coordinates(sd, [frac[..., 1], frac[..., 0]], order=1, mode="constant", cval=-1.0).astype(np.float32)


def _local_problem(patch: np.ndarray, goal, config: LocalTrainConfig, free_start: bool = False) -> bool:
    """Whether a path of at most ``detour`` x the straight line joins the robot and ``goal`` on the patch
    (``free_start``: the robot's own cell counts as free, for a robot that drove near an obstacle)."""
    r = config.patch_resolution
    x0, _, y0, _ = config.patch_extent
    ok = patch > EMBODIMENT.radius
    start = (int((0 - y0) / r), int((0 - x0) / r))
    if free_start:
        ok[start] = True
    end = (int((goal[1] - y0) / r), int((goal[0] - x0) / r))
    if not (0 <= end[0] < ok.shape[0] and 0 <= end[1] < ok.shape[1]) or not (ok[start] and ok[end]):
        return False
    dist, _ = MCP_Geometric(np.where(ok, 1.0, np.inf), fully_connected=True).find_costs([start], [end])
    return bool(dist[end] * r <= config.detour * np.linalg.norm(goal) + 0.2)


def make_samples(seed: int, config: LocalTrainConfig, planner: LocalPlannerConfig, n: int) -> dict:
    """Training samples of one procedural house (see the module docstring).

    Returns
    -------
    dict of arrays: ``depth`` (n, h, w) float32 normalised, ``goal`` (n, 2) robot frame [m],
    ``sd`` (n, ny, nx) float32 robot-frame signed distance [m], ``pose`` (n, 3) world [m, rad]
    """
    house = _HouseSurvey(seed, config)
    rng = house.rng
    camera = Camera(house.scene, CameraConfig(width=planner.depth_width, height=planner.depth_height))
    out = {"depth": [], "goal": [], "sd": [], "pose": []}
    tries = 0
    while len(out["goal"]) < n and tries < 30 * n and len(house.cells):
        tries += 1
        pose, goal, patch = house.draw_problem(rng)
        if patch is None:
            continue
        obs = camera.render(camera_pose(pose[0], pose[1], pose[2], EMBODIMENT.camera_height))
        out["depth"].append(normalise_depth(obs.depth, planner))
        out["goal"].append(goal.astype(np.float32))
        out["sd"].append(patch)
        out["pose"].append(pose)
    return _stack(out)


def _stack(out: dict) -> dict:
    return {k: np.asarray(v, np.float32) for k, v in out.items()}


class _HouseSurvey:
    """One training house, its survey map and signed distance, and the rng that drew the survey
    (drawing on from it gives :func:`make_samples`'s samples)."""

    def __init__(self, seed: int, config: LocalTrainConfig):
        self.config = config
        self.scene = generate_house(seed)
        self.grid = NavGrid(self.scene)
        self.rng = np.random.default_rng([config.seed, seed])
        self.occ = survey_map(self.scene, self.grid, self.rng, config)
        self.sd = signed_distance(self.occ)
        self.cells = np.argwhere(self.sd > config.clearance)

    def draw_problem(self, rng) -> tuple:
        """A pose (x, y, yaw) on the surveyed free space, a goal (2,) robot frame [m] and its
        robot-frame signed-distance patch, or ``None`` as the patch where the draw is no local problem."""
        cfg = self.config
        xy = self.occ.frame.to_world(self.cells[rng.integers(len(self.cells))])[0]
        if not self.grid.is_traversable(xy):  # the camera must not stand inside furniture the survey missed
            return None, None, None
        pose = (float(xy[0]), float(xy[1]), float(rng.uniform(-np.pi, np.pi)))
        dist = rng.uniform(*cfg.goal_range)
        bearing = np.deg2rad(rng.uniform(-cfg.goal_bearing_deg, cfg.goal_bearing_deg))
        goal = np.array([dist * np.cos(bearing), dist * np.sin(bearing)])
        patch = robot_patch(self.sd, self.occ, pose, cfg)
        return pose, goal, (patch if _local_problem(patch, goal, cfg) else None)


def on_policy_samples(seed: int, planner: LocalPlanner, config: LocalTrainConfig, round_index: int = 0) -> tuple[dict, dict]:
    """Samples at the states the network itself visits on one training house (DAgger's data).

    ``config.dagger_problems_per_house`` local problems (drawn as :func:`make_samples` draws its
    samples, from an rng of their own per round) are driven in closed loop on live depth
    (:func:`lognav.planning.closed_loop.drive_closed_loop`; a drive ends on the goal, on leaving the
    house's navigable grid or after ``dagger_max_steps``). Every state where the network was asked
    for a path (goal farther than the executor's straight last stretch) is a sample: its frame, its
    goal and the cost patch of the survey map around it, so the loss teaches the network on the
    places its own paths lead to, near the obstacles it brushed included.

    Returns
    -------
    samples : dict of arrays, as :func:`make_samples`
    drives : dict, ``problems``, ``reached``, ``collisions`` (counts) of the drives
    """
    cfg, pcfg = config, planner.config
    house = _HouseSurvey(seed, cfg)
    rng = np.random.default_rng([cfg.seed, seed, 1 + round_index])
    camera = Camera(house.scene, CameraConfig(width=pcfg.depth_width, height=pcfg.depth_height))
    executor = ExecutorConfig()
    out = {"depth": [], "goal": [], "sd": [], "pose": []}

    def keep(pose, goal_robot, depth):
        if np.linalg.norm(goal_robot) <= executor.straight_within:  # driven straight, not planned
            return
        patch = robot_patch(house.sd, house.occ, pose, cfg)
        if not _local_problem(patch, goal_robot, cfg, free_start=True):
            return
        out["depth"].append(normalise_depth(depth, pcfg))
        out["goal"].append(np.asarray(goal_robot, np.float32))
        out["sd"].append(patch)
        out["pose"].append(pose)

    drives = {"problems": 0, "reached": 0, "collisions": 0}
    tries = 0
    while drives["problems"] < cfg.dagger_problems_per_house and tries < 30 * cfg.dagger_problems_per_house \
            and len(house.cells):
        tries += 1
        pose, goal, patch = house.draw_problem(rng)
        if patch is None:
            continue
        goal_world = robot_to_world(goal, pose[:2], pose[2])[0]
        res = drive_closed_loop(planner, camera, house.grid, pose, goal_world, executor,
                                max_steps=cfg.dagger_max_steps, on_state=keep)
        drives["problems"] += 1
        drives["reached"] += int(res["reached"])
        drives["collisions"] += int(not res["collision_free"])
    return _stack(out), drives


def sample_patch(sd: torch.Tensor, points: torch.Tensor, config: LocalTrainConfig) -> torch.Tensor:
    """Bilinear samples of robot-frame patches ``sd`` (b, ny, nx) at ``points`` (b, m, 2) [m] -> (b, m)."""
    x0, x1, y0, y1 = config.patch_extent
    gx = (points[..., 0] - x0) / (x1 - x0) * 2 - 1
    gy = (points[..., 1] - y0) / (y1 - y0) * 2 - 1
    grid = torch.stack([gx, gy], -1)[:, :, None, :]
    return torch.nn.functional.grid_sample(sd[:, None], grid, mode="bilinear", padding_mode="border",
                                           align_corners=False)[:, 0, :, 0]


def imperative_loss(keypoints, fear_logit, goal, sd, config: LocalTrainConfig) -> tuple[torch.Tensor, dict]:
    """The training loss (module docstring) and its terms, averaged over the batch."""
    pts = path_samples(keypoints)
    d = sample_patch(sd, pts, config)
    cost = torch.relu(config.cost_radius - d) / config.cost_radius
    obstacle = cost.mean(1)
    seg = torch.cat([keypoints[:, :1], keypoints[:, 1:] - keypoints[:, :-1]], 1).norm(dim=2).sum(1)
    motion = seg / goal.norm(dim=1).clamp_min(0.5) - 1
    goal_term = torch.log((goal - keypoints[:, -1]).norm(dim=1) + 1)
    collides = (d.min(1).values < EMBODIMENT.radius).float().detach()
    fear = torch.nn.functional.binary_cross_entropy_with_logits(fear_logit, collides, reduction="none")
    shortfall = (torch.relu(config.safe_distance - d) / config.safe_distance).amax(1)
    total = (config.obstacle_weight * obstacle + config.motion_weight * motion + config.goal_weight * goal_term
             + config.fear_weight * fear + config.clearance_weight * shortfall)
    terms = {"obstacle": obstacle.mean().item(), "motion": motion.mean().item(), "goal": goal_term.mean().item(),
             "fear": fear.mean().item(), "clearance": shortfall.mean().item(),
             "collision_share": collides.mean().item()}
    return total.mean(), terms


def build_dataset(seeds, config: LocalTrainConfig, planner: LocalPlannerConfig, desc: str) -> dict:
    parts = [make_samples(s, config, planner, config.samples_per_house) for s in tqdm(seeds, desc=desc)]
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def _fit(train: dict, tune: dict, cfg: LocalTrainConfig, pcfg: LocalPlannerConfig, progress: bool,
         desc: str) -> tuple[LocalPlannerNet, list]:
    """Train a fresh network on ``train`` for ``cfg.epochs``; the epoch with the best loss on
    ``tune`` is kept. Seeded by ``cfg.seed`` alone, so a rerun on the same data gives the same weights."""
    torch.manual_seed(cfg.seed)
    tensors = {k: {n: torch.from_numpy(v[n]) for n in ("depth", "goal", "sd")} for k, v in (("train", train), ("tune", tune))}
    net = LocalPlannerNet(pcfg)
    opt = torch.optim.AdamW(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, cfg.epochs)
    gen = torch.Generator().manual_seed(cfg.seed)
    history, best, best_state = [], np.inf, None
    n = len(train["goal"])
    for epoch in tqdm(range(cfg.epochs), desc=desc, disable=not progress):
        net.train()
        order = torch.randperm(n, generator=gen)
        sums: dict = {}
        for i in range(0, n, cfg.batch_size):
            idx = order[i:i + cfg.batch_size]
            t = tensors["train"]
            kp, fear = net(t["depth"][idx, None], t["goal"][idx])
            loss, terms = imperative_loss(kp, fear, t["goal"][idx], t["sd"][idx], cfg)
            opt.zero_grad()
            loss.backward()
            opt.step()
            for k, v in {"loss": loss.item(), **terms}.items():
                sums[k] = sums.get(k, 0.0) + v * len(idx) / n
        sched.step()
        net.eval()
        with torch.no_grad():
            t = tensors["tune"]
            kp, fear = net(t["depth"][:, None], t["goal"])
            vloss, vterms = imperative_loss(kp, fear, t["goal"], t["sd"], cfg)
        history.append({"epoch": epoch, "train": {k: round(v, 5) for k, v in sums.items()},
                        "tune": {"loss": round(vloss.item(), 5), **{k: round(v, 5) for k, v in vterms.items()}}})
        if vloss.item() < best:
            best, best_state = vloss.item(), {k: v.clone() for k, v in net.state_dict().items()}
    net.load_state_dict(best_state)
    net.eval()
    return net, history


def weights_digest(net) -> str:
    """sha256 of the network's parameters and buffers, in state-dict order."""
    return hashlib.sha256(b"".join(v.numpy().tobytes() for v in net.state_dict().values())).hexdigest()


def train_local_planner(config: LocalTrainConfig | None = None, planner: LocalPlannerConfig | None = None,
                        weights_path=WEIGHTS_PATH, log_path=DEFAULT_LOG, progress: bool = True) -> dict:
    """Generate the data, train, keep the best validation epoch, write weights and log.

    Returns
    -------
    dict
        The log: per-epoch train and validation terms, data sizes, durations, provenance.
    """
    cfg = config or LocalTrainConfig()
    pcfg = planner or LocalPlannerConfig()
    t0 = time.perf_counter()
    train_seeds = list(TRAIN_HOUSE_SEEDS[:cfg.train_houses])
    with torch_threads(1):  # one thread: the same weights on every rerun and machine
        train = build_dataset(train_seeds, cfg, pcfg, "planner data (train houses)")
        tune = build_dataset(list(TUNE_HOUSE_SEEDS[:cfg.tune_houses]), replace(cfg, samples_per_house=80), pcfg,
                             "planner data (tune houses)")
        t_data = time.perf_counter() - t0
        net, history = _fit(train, tune, cfg, pcfg, progress, "planner epochs")
        rounds = []
        for r in range(cfg.dagger_rounds):
            t_round = time.perf_counter()
            start_digest = weights_digest(net)  # round 1: the weights dagger_rounds=0 would ship
            policy = LocalPlanner(net, {})
            parts, drives = [], {"problems": 0, "reached": 0, "collisions": 0}
            for seed in tqdm(train_seeds, desc=f"planner on-policy round {r + 1}", disable=not progress):
                samples, d = on_policy_samples(seed, policy, cfg, r)
                parts.append(samples)
                drives = {k: drives[k] + d[k] for k in drives}
            parts = [p for p in parts if len(p["goal"])]  # a house whose drives kept no state adds nothing
            extra = {k: np.concatenate([p[k] for p in parts]) if parts else train[k][:0] for k in train}
            train = {k: np.concatenate([train[k], extra[k]]) for k in train}
            # the drives score the network of the round before: its closed-loop record on TRAIN houses
            rounds.append({"round": r + 1, "start_weights_sha256": start_digest, "n_added": int(len(extra["goal"])),
                           "n_train": int(len(train["goal"])),
                           "drives": drives,
                           "driven_reached": round(drives["reached"] / max(drives["problems"], 1), 4),
                           "driven_collisions": round(drives["collisions"] / max(drives["problems"], 1), 4)})
            net, history = _fit(train, tune, cfg, pcfg, progress, f"planner epochs (round {r + 1})")
            rounds[-1]["seconds"] = round(time.perf_counter() - t_round, 1)
    digest = weights_digest(net)
    log = {"config": asdict(cfg), "planner": asdict(pcfg), "n_train": int(len(train["goal"])), "dagger": rounds,
           "n_tune": int(len(tune["goal"])), "train_houses": list(TRAIN_HOUSE_SEEDS[:cfg.train_houses]),
           "tune_houses": list(TUNE_HOUSE_SEEDS[:cfg.tune_houses]),
           "best_epoch": int(np.argmin([h["tune"]["loss"] for h in history])), "history": history,
           "weights_sha256": digest, "durations_s": {"data": round(t_data, 1), "total": round(time.perf_counter() - t0, 1)},
           "provenance": provenance()}
    if weights_path is not None:
        LocalPlanner(net, {k: log[k] for k in ("best_epoch", "weights_sha256", "n_train")}).save(weights_path)
        size = Path(weights_path).stat().st_size
        if size > MAX_WEIGHTS_BYTES:
            raise RuntimeError(f"planner weights are {size / 1e6:.1f} MB, over the {MAX_WEIGHTS_BYTES / 1e6:.0f} MB limit")
    if log_path is not None:
        atomic_write_text(log_path, json.dumps(log, indent=1, default=str))
    log["net"] = net
    return log


def main(argv=None) -> int:
    """``lognav train planner`` / ``python -m lognav.planning.train_local``."""
    log = train_local_planner()
    print(f"local planner: best epoch {log['best_epoch']}, tune loss {log['history'][log['best_epoch']]['tune']['loss']}, "
          f"{log['durations_s']['total']:.0f} s; weights {WEIGHTS_PATH}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
