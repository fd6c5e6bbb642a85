"""Configs of every stage in one place, and the named variants (ablations) as ``replace`` entries.

Each stage has a frozen dataclass with a docstring per field whose defaults are the paper's
values where the paper (or the reference code it builds on) gives them and they run on a CPU.
Variants are ``dataclasses.replace`` of a default, named here, so a table row or an ablation is
one dictionary key.
"""

from __future__ import annotations

from dataclasses import replace

from .agent.loop import AgentLoopConfig
from .baselines.cow import CowConfig
from .baselines.esc import EscConfig
from .baselines.hovsg import HovsgConfig
from .baselines.l3mvn import L3mvnConfig
from .baselines.lognav_agent import VARIANTS as LOGNAV_VARIANTS
from .baselines.lognav_agent import LogNavConfig
from .baselines.pixnav import PixNavConfig
from .baselines.semantic_frontier import SemanticFrontierConfig
from .baselines.vlfm import VlfmConfig
from .embodiment import EMBODIMENT, Embodiment
from .encoders.crops import CropConfig
from .encoders.image_tower import TowerConfig
from .encoders.train import ZERO_SHOT_WITHHELD, TrainConfig
from .eval.harness import HarnessConfig
from .eval.robot_tables import RobotTableConfig
from .eval.runner import RunnerConfig
from .eval.tables import SimTableConfig
from .eval.task_runs import TaskRunsConfig
from .explore.config import ExplorationConfig
from .memory.alternatives import AlternativesConfig
from .memory.field import FieldConfig
from .memory.mapping import MappingConfig
from .memory.floor import FloorEvidenceConfig
from .memory.occupancy import OccupancyConfig
from .memory.query import QueryConfig
from .memory.rooms import RoomSegConfig
from .memory.topology import TopologyConfig
from .planning.classical import ClassicalPlannerConfig
from .planning.executor import ExecutorConfig
from .planning.global_plan import GlobalPlanConfig
from .planning.local_planner import LocalPlannerConfig
from .planning.train_local import LocalTrainConfig
from .scenes.navigability import AgentConfig
from .scenes.homes import HomeConfig
from .scenes.procedural import HouseConfig
from .sim.camera import CameraConfig
from .sim.physics import PhysicsConfig

FIELD_CONFIGS = {
    "default": FieldConfig(),
    # Topo-Field's own sizes (18 levels x 8 features, 2^20 table, hidden 600, lr 1e-4): ~150 M
    # parameters, far too slow to train per scene on two CPU cores; kept for users with time.
    "paper_size": replace(FieldConfig(), levels=18, features_per_level=8, log2_table_size=20, scale=2.0,
                          hidden=600, lr=1e-4, steps=20_000, max_seconds=3_600.0),
    "tiny": replace(FieldConfig(), levels=8, log2_table_size=12, hidden=64, steps=60, batch_size=1024),
    # the training choices compared by ``lognav bench field_tuning`` on tuning houses
    "uniform_sampling": replace(FieldConfig(), balance=0.0),
    "grid_lr_1e-3": replace(FieldConfig(), grid_lr=1e-3),
    "uniform_grid_lr_1e-3": replace(FieldConfig(), balance=0.0, grid_lr=1e-3),
}
"""Neural field variants."""

QUERY_CONFIGS = {
    "default": QueryConfig(),
    "semantic_only": replace(QueryConfig(), text_weights=(("semantic", 1.0),)),
    "vision_only": replace(QueryConfig(), text_weights=(("vision", 1.0),), image_weights=(("vision", 1.0),)),
}
"""Query scoring variants (which heads answer a goal)."""

TOWER_TRAINING_CONFIGS = {
    "default": TrainConfig(),
    # beyond the paper: zero-shot on categories the tower never saw (``lognav bench encoders``)
    "zero_shot_withheld": replace(TrainConfig(), withheld=ZERO_SHOT_WITHHELD),
}
"""Image-tower training variants."""

LOCAL_PLANNER_CONFIGS = {
    "default": LocalPlannerConfig(),
    # goals nearer than training's 1 m planned as 1 m ones and cut
    # (TUNE houses, the weights before the DAgger round: reached 0.9125 -> 0.9175)
    "near_goal_rule": replace(LocalPlannerConfig(), min_goal_distance=1.0),
}
"""Local planner inference variants (the shipped weights' shape; apply one to a loaded planner
with ``planner.with_inference(min_goal_distance=...)``)."""

LOGNAV_METHOD_CONFIGS = LOGNAV_VARIANTS
"""LOG-Nav and its ablations as registered methods (``lognav``, ``lognav_no_global``,
``lognav_point_nav``, ``lognav_oracle``, ``lognav_llamacpp``): ``replace`` entries of the default
:class:`~lognav.baselines.lognav_agent.LogNavConfig`, kept in :mod:`lognav.baselines.lognav_agent`
(the method registry reads them there) and named here with the other variants."""

DEFAULTS = {
    "embodiment": EMBODIMENT,
    "global_plan": GlobalPlanConfig(),
    "local_planner": LocalPlannerConfig(),
    "local_planner_training": LocalTrainConfig(),
    "classical_planner": ClassicalPlannerConfig(),
    "executor": ExecutorConfig(),
    "agent_loop": AgentLoopConfig(),
    "episodes": RunnerConfig(),
    "harness": HarnessConfig(),
    "lognav_method": LogNavConfig(),
    "cow": CowConfig(),
    "semantic_frontier": SemanticFrontierConfig(),
    "l3mvn": L3mvnConfig(),
    "esc": EscConfig(),
    "vlfm": VlfmConfig(),
    "pixnav": PixNavConfig(),
    "hovsg": HovsgConfig(),
    "tab_sim": SimTableConfig(),
    "robot_tables": RobotTableConfig(),
    "tab_runs": TaskRunsConfig(),
    "physics": PhysicsConfig(),
    "agent": AgentConfig(),
    "house": HouseConfig(),
    "home": HomeConfig(),
    "camera": CameraConfig(),
    "exploration": ExplorationConfig(),
    "occupancy": OccupancyConfig(),
    "floor_evidence": FloorEvidenceConfig(),
    "room_segmentation": RoomSegConfig(),
    "topology": TopologyConfig(),
    "mapping": MappingConfig(),
    "field": FIELD_CONFIGS["default"],
    "query": QUERY_CONFIGS["default"],
    "goal_alternatives": AlternativesConfig(),
    "crops": CropConfig(),
    "image_tower": TowerConfig(),
    "image_tower_training": TrainConfig(),
}
"""The default config of every stage, in pipeline order. Configs nest where one stage runs
another (``MappingConfig.field`` is a :class:`FieldConfig`, ``MappingConfig.occupancy`` an
:class:`OccupancyConfig` or None for the recording's own)."""

CONFIG_TYPES = (Embodiment, AgentConfig, HouseConfig, HomeConfig, CameraConfig, ExplorationConfig, OccupancyConfig,
                FloorEvidenceConfig, RoomSegConfig,
                TopologyConfig, MappingConfig, FieldConfig, QueryConfig, AlternativesConfig, CropConfig, TowerConfig, TrainConfig,
                GlobalPlanConfig, LocalPlannerConfig, LocalTrainConfig, ClassicalPlannerConfig, ExecutorConfig,
                AgentLoopConfig, RunnerConfig, PhysicsConfig, HarnessConfig, LogNavConfig, CowConfig, SemanticFrontierConfig,
                L3mvnConfig, EscConfig, VlfmConfig, PixNavConfig, HovsgConfig, SimTableConfig, RobotTableConfig, TaskRunsConfig)
"""Every config dataclass of the package (``tests/test_configs.py`` checks none is missing)."""


def get(registry: dict, name: str):
    """Look up a named variant with a helpful error."""
    if name not in registry:
        raise KeyError(f"unknown variant {name!r}; available: {', '.join(sorted(registry))}")
    return registry[name]
