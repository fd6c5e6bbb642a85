"""Navigation methods by name: LOG-Nav and the paper's peers, run alike by one harness.

A method is registered under a name (:func:`register_method`) with a factory that makes it for one
house (:class:`HouseContext`: the live camera, the shared encoder, the prior map for methods that
use one). What the factory returns is either

* a :class:`NavigationPolicy`: the ``reset`` / ``act`` shape :func:`lognav.sim.env.run_policy`
  drives, plus :meth:`~NavigationPolicy.set_goal` before each episode and
  :meth:`~NavigationPolicy.report` after it (the peers, e.g. :mod:`lognav.baselines.cow`); or
* an :class:`EpisodeRunner` with ``run_episode(env, goal, start)``: for a method that drives the
  :class:`~lognav.sim.env.Env` itself, as :class:`lognav.agent.loop.NavigationAgent` does
  (LOG-Nav and its ablations, :mod:`lognav.baselines.lognav_agent`).

Both end in one :class:`EpisodeReport` (what the method itself knows: no ground truth), which the
harness (:mod:`lognav.eval.harness`) scores into the same per-episode record as
:func:`lognav.eval.runner.score_episode` writes for LOG-Nav today.

Usage::

    from lognav.baselines import available_methods, get_method
    spec = get_method("cow")               # MethodSpec: factory, tasks, prior map or not
    available_methods()                    # ['cow', 'lognav', 'lognav_llamacpp', 'lognav_no_global', ...]

    from lognav.eval.harness import run_method
    records = run_method("cow", scene, "runs/cow.jsonl")   # resumable

Methods that map as they go (``prior_map=False``) start every episode with no map: their
``reset`` discards whatever the last episode saw.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Protocol, runtime_checkable

import numpy as np

from ..errors import UsageError
from ..sim.camera import CameraConfig
from ..sim.env import Env, EpisodeLog, Policy
from ..sim.robot import Pose2D


@dataclass(frozen=True)
class Goal:
    """What an episode asks for, as every method receives it (the same goal perception for all).

    Attributes
    ----------
    task : str
        ``"objectnav"``, ``"instancenav_text"`` or ``"instancenav_image"``.
    text : str or None
        The text goal: a category (``"chair"``) or an instance with its room
        (``"the chair in the bedroom"``).
    image : (h, w, 3) uint8 or None
        The image goal: a crop of the goal object (:func:`lognav.encoders.crops.crop_instance`).
    any_instance : bool
        Any object answering the text will do (ObjectNav).
    p_end : (3,) float or None
        World frame [m]: the true goal point, for a method registered with ``oracle=True`` only
        (the oracle-goal ablation; then ``text`` and ``image`` are None).
    outline : (k, 2) float or None
        World frame [m]: with ``p_end``, the goal object's true footprint outline.
    """

    task: str
    text: str | None = None
    image: np.ndarray | None = field(default=None, repr=False)
    any_instance: bool = False
    p_end: tuple | None = None
    outline: np.ndarray | None = field(default=None, repr=False)


@dataclass
class EpisodeReport:
    """How an episode ended, as the method knows it; the fields :func:`~lognav.eval.runner.score_episode` reads.

    Attributes
    ----------
    outcome : str
        ``"arrived"`` (the method stopped where it believes the goal is) or ``"error"``.
    reason : str
        Why, in words.
    failure : str or None
        For an error: ``"not_found"``, ``"plan_failed"``, ``"stuck"`` or ``"timeout"``.
    p_end : list of float or None
        ``(x, y, z)`` world frame [m]: where the method localised the goal, if it did.
    execution : dict
        ``steps`` (camera frames), ``local_replans``, ``global_replans``, ``troubles`` (dict),
        ``planner_calls`` (dict), ``step_ms_median`` (float or None) [ms].
    seconds : float
        Wall time of the episode [s].
    goal_confidence : float or None
        The method's confidence in ``p_end``.
    """

    outcome: str
    reason: str
    failure: str | None
    p_end: list | None
    execution: dict
    seconds: float
    goal_confidence: float | None = None


def execution_counts(steps: int, step_seconds=(), **counts) -> dict:
    """The ``execution`` dict of an :class:`EpisodeReport` for a method without LOG-Nav's replans.

    Parameters
    ----------
    steps : int
        Camera frames of the episode.
    step_seconds : sequence of float
        Wall time of each step [s], for ``step_ms_median``.
    **counts
        Overrides (``local_replans``, ``troubles``, ...).
    """
    out = {"steps": int(steps), "local_replans": 0, "global_replans": 0, "troubles": {}, "planner_calls": {},
           "step_ms_median": round(float(np.median(step_seconds)) * 1e3, 2) if len(step_seconds) else None}
    out.update(counts)
    return out


@dataclass
class HouseContext:
    """What a method's factory gets for one house (nothing of the house's ground truth).

    Attributes
    ----------
    scene_name : str
    camera : CameraConfig
        The live camera every method sees through.
    encoder : lognav.encoders.Encoder
        The shared towers (``encode_text``, ``encode_image``).
    prior_map : callable or None
        Returns the map a prior exploration of the house built (a
        :class:`lognav.pipeline.MappedScene`); for methods registered with ``prior_map=True`` only.
    config : object or None
        The method's own config (its dataclass), None for its defaults.
    """

    scene_name: str
    camera: CameraConfig
    encoder: object
    prior_map: Callable | None = None
    config: object | None = None


@runtime_checkable
class NavigationPolicy(Policy, Protocol):
    """A :class:`lognav.sim.env.Policy` that is told its goal and reports how the episode ended."""

    def set_goal(self, goal: Goal) -> None:
        """The next episode's goal (called before ``reset``)."""

    def report(self, log: EpisodeLog) -> EpisodeReport:
        """How the episode :func:`~lognav.sim.env.run_policy` just ran ended."""


@runtime_checkable
class EpisodeRunner(Protocol):
    """A method that drives the environment itself."""

    def run_episode(self, env: Env, goal: Goal, start: Pose2D) -> EpisodeReport:
        """Run one episode from ``start`` in ``env`` (``env.reset`` included)."""


@dataclass(frozen=True)
class MethodSpec:
    """A registered method.

    Attributes
    ----------
    name : str
    factory : callable
        ``factory(context: HouseContext)`` -> :class:`NavigationPolicy` or :class:`EpisodeRunner`.
    tasks : tuple of str
        The tasks it takes (a text-only method has no ``"instancenav_image"``).
    prior_map : bool
        It navigates on the map of a prior exploration (LOG-Nav, HOV-SG); False: it maps as it
        goes and starts every episode with no map.
    summary : str
        One line: the paper and its core idea.
    oracle : bool
        The harness gives it the true goal point and footprint (:attr:`Goal.p_end`) instead of the
        text or image: an upper bound that separates goal-finding errors from navigation ones, not
        a peer.
    """

    name: str
    factory: Callable
    tasks: tuple
    prior_map: bool
    summary: str = ""
    oracle: bool = False


ALL_TASKS = ("objectnav", "instancenav_text", "instancenav_image")
"""The tasks of :data:`lognav.eval.episodes.TASKS` (repeated here: methods sit below the evaluation)."""

METHODS: dict[str, MethodSpec] = {}
"""Registered methods by name; the package's own (``cow``, ``lognav`` and its ablations) join on the first
:func:`get_method` or :func:`available_methods` call, so that importing the registry loads
neither the agent nor the explorer."""


def register_method(name: str, factory: Callable, tasks=ALL_TASKS, prior_map: bool = False, summary: str = "",
                    overwrite: bool = False, oracle: bool = False) -> MethodSpec:
    """Register a navigation method under ``name``.

    Parameters
    ----------
    name : str
    factory : callable
        ``factory(context: HouseContext)`` -> :class:`NavigationPolicy` or :class:`EpisodeRunner`,
        made once per house.
    tasks : iterable of str
        The tasks it takes, among :data:`ALL_TASKS`.
    prior_map : bool
        See :class:`MethodSpec`.
    summary : str
    overwrite : bool
        Replace a method already registered under ``name``.
    oracle : bool
        See :class:`MethodSpec`.

    Raises
    ------
    UsageError
        A name already taken (without ``overwrite``) or a task that does not exist.
    """
    if not isinstance(name, str) or not name:
        raise UsageError(f"a method name must be a non-empty string, got {name!r}")
    if name in METHODS and not overwrite:
        raise UsageError(f"method {name!r} is already registered; pass overwrite=True to replace it")
    tasks = tuple(tasks)
    bad = [t for t in tasks if t not in ALL_TASKS]
    if bad or not tasks:
        raise UsageError(f"method {name!r}: unknown tasks {bad or 'none given'}; give some of {ALL_TASKS}")
    spec = MethodSpec(name, factory, tasks, bool(prior_map), summary, bool(oracle))
    METHODS[name] = spec
    return spec


def available_methods() -> list[str]:
    """The registered method names, sorted."""
    _register_builtins()
    return sorted(METHODS)


def get_method(name: str) -> MethodSpec:
    """The method registered as ``name``.

    Raises
    ------
    UsageError
        ``name`` is not registered; the message lists the registered names.
    """
    _register_builtins()
    if name not in METHODS:
        raise UsageError(f"unknown navigation method {name!r}; registered methods: {', '.join(sorted(METHODS))} "
                         "(add one with lognav.baselines.register_method)")
    return METHODS[name]


PEER_MODULES = ("cow", "l3mvn", "esc", "vlfm", "pixnav", "hovsg")
"""The peers' modules under :mod:`lognav.baselines`, each with ``NAME``, ``TASKS``, ``PRIOR_MAP``,
``SUMMARY`` and ``make(context)``; registered in this order on first use."""

_BUILTINS_DONE = False


def _register_builtins() -> None:
    """Register the package's own methods on first use (importing them here would load the agent
    and planner for a caller who only wants the names' protocol)."""
    global _BUILTINS_DONE
    if _BUILTINS_DONE:
        return
    _BUILTINS_DONE = True
    import importlib

    from . import lognav_agent

    for module_name in PEER_MODULES:
        peer = importlib.import_module(f"{__name__}.{module_name}")
        if peer.NAME not in METHODS:
            register_method(peer.NAME, peer.make, peer.TASKS, peer.PRIOR_MAP, peer.SUMMARY)
    # LOG-Nav and its ablations: one entry each of lognav_agent.VARIANTS
    for name, config in lognav_agent.VARIANTS.items():
        if name not in METHODS:
            register_method(name, lognav_agent.factory(config), lognav_agent.TASKS, lognav_agent.PRIOR_MAP,
                            lognav_agent.SUMMARIES[name], oracle=config.oracle)


__all__ = ["ALL_TASKS", "METHODS", "PEER_MODULES", "EpisodeReport", "EpisodeRunner", "Goal", "HouseContext", "MethodSpec",
           "NavigationPolicy", "available_methods", "execution_counts", "get_method", "register_method"]
