"""HOV-SG: descend a floor -> room -> object graph of a complete scan, follow a static skeleton path.

Werby, Huang, Büchner, Valada, Burgard: "Hierarchical Open-Vocabulary 3D Scene Graphs for
Language-Grounded Robot Navigation", RSS 2024 (arXiv 2403.17846).

Core idea: map first, navigate after. A complete RGB-D scan of the building is turned into
open-vocabulary segments (SAM masks with CLIP features) merged across views into 3D objects;
floors are cut by a height histogram, rooms by a watershed on a wall map; the result is a
hierarchical graph (floors -> rooms -> objects). A query such as "the towel in the bathroom" is
split by an LLM into that hierarchy (room "bathroom", object "towel"); the goal is found by
descending the graph (the room whose name is most similar to the query's room, then the object
inside it most similar to the query's object), and the robot follows a path planned once on a
Voronoi graph of the free space, without a local planner and without replanning.

What differs here
-----------------
* The map: ``prior_map=True``; the map of the same prior exploration LOG-Nav navigates on
  (``HouseContext.prior_map()``, a :class:`lognav.pipeline.MappedScene`). Its objects are the
  bundle's ``tracks`` (mask tracks already merged across views and named zero-shot by our image
  tower, :mod:`lognav.memory.observations`), its rooms the regions of the topometric graph with
  their ``room_type`` and ``polygon`` (:mod:`lognav.memory.topology`); one floor. The neural
  field is not queried.
* The hierarchy split (:func:`split_goal`): no LLM. "the X in the Y" is parsed and X, Y looked
  up in our vocabulary (:func:`lognav.categories.object_category`,
  :func:`lognav.categories.region_type`, aliases included); what the vocabulary does not know
  goes to the text tower (``encoder.encode_text``, cosines): the object is the category whose
  caption "a {category}" is nearest "a X", the room the type for which "the {type}" is nearest
  "the Y". A text without "in the" names a room only where some caption
  "a {category} in the {type}" is nearer the text than the bare "a {category}". ObjectNav goals
  (``Goal.any_instance``) have no room.
* The descent: the regions of the named type (where the house has none, of the present type
  whose caption is nearest the goal text), then the track of the goal's category with the
  highest confidence inside them (:meth:`lognav.memory.topology.TopoGraph.region_of`: point in
  polygon, or the nearest region within 0.5 m); where those rooms hold none, the
  highest-confidence track of the category anywhere; where no track has the category, the
  episode ends at once as ``"not_found"``. A track's category is its label (the tower's
  zero-shot name), so "most similar object" is "named so, most confidently".
* The path: the skeleton (:func:`skimage.morphology.skeletonize`, the discrete medial axis: a
  Voronoi graph of the free space) of the map's free cells eroded by the robot radius plus
  :attr:`HovsgConfig.skeleton_margin`, as a :mod:`networkx` graph of skeleton pixels with
  8-neighbour edges weighted by their length; start and approach point join their nearest
  skeleton pixels (of one connected skeleton piece) by straight segments that the map shows
  clear; the shortest path between them, simplified (Ramer-Douglas-Peucker within
  :attr:`HovsgConfig.simplify_tolerance`, a shortcut only where the map shows it clear). The
  skeleton graph is built once per house and shared by its episodes. The approach point: the
  free cell with :attr:`HovsgConfig.approach_margin` more clearance than the robot radius
  nearest the track's centroid (within :attr:`HovsgConfig.approach_distance`), in the track's
  region where it has one (else a cell behind the wall the object stands against would do),
  that joins the start's skeleton piece.
* The execution: ``MoveTo`` each waypoint in turn, a ``Look`` every
  :attr:`HovsgConfig.look_spacing` of driving so that frames count towards the 500-frame limit
  as the others' do (HOV-SG itself looks at nothing while it drives: the frames are only the
  clock); no local planner: the first blocked move ends the episode as ``"stuck"``, nothing is
  replanned. At the goal the robot turns to the object and stops. Turning costs no frame
  (LOG-Nav's executor also turns within a step).
* Tasks: ObjectNav and text InstanceNav (the paper's table has HOV-SG on ObjectNav; a text
  instance goal is what its hierarchy is for); no image goals.
* Parameters (:class:`HovsgConfig`) are ours, not chosen on TUNE houses.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass

import networkx as nx
import numpy as np
from scipy import ndimage

from ..categories import OBJECT_CATEGORIES, REGION_TYPES, UnknownCategoryError, object_category, region_type
from ..encoders.crops import caption
from ..memory.occupancy import FREE, OCCUPIED, OccupancyMap
from ..memory.topology import TopoGraph
from ..planning.grid import line_clear
from ..sim.env import Env, Look, MoveTo, SetHeading, Stop, StepResult
from ..sim.robot import Pose2D
from . import EpisodeReport, Goal, HouseContext, execution_counts

NAME = "hovsg"
TASKS = ("objectnav", "instancenav_text")
PRIOR_MAP = True
SUMMARY = ("HOV-SG (Werby et al., RSS 2024): a room -> object graph of a complete scan, the goal found by "
           "descending it, a static path on the free space's skeleton")

_IN_THE = re.compile(r"^\s*(?:the |a |an )?(?P<object>.+?)\s+in\s+(?:the |a |an )?(?P<room>.+?)\s*[.!?]?\s*$")
"""``"the X in the Y"``: the phrase a text instance goal is given in (:mod:`lognav.eval.episodes`)."""

_NEAREST_CHECKED = 200
"""Skeleton pixels tried, nearest first, when a point is joined to the skeleton by a straight segment."""

_APPROACH_TRIED = 40
"""Approach cells tried, nearest the goal first, for one that joins the start's skeleton piece."""

_REGION_GROWTH = 0.1
"""The goal region's polygon is grown by this for the approach point [m]: a region's outline
may run a little inside its walls; an approach cell keeps more than the robot radius (0.18 m)
from any wall, so a cell beyond a wall stays out."""


@dataclass(frozen=True)
class HovsgConfig:
    """HOV-SG's parameters (defaults ours; to be chosen on TUNE houses)."""

    approach_distance: float = 1.2
    """The approach point (the map cell nearest the goal track's centroid with the skeleton's
    clearance) may lie at most this far from the centroid in the plane [m]; farther, the goal
    counts as unreachable (``"plan_failed"``). Above the 1.0 m success radius, which counts from
    the object's surface: a large object's centroid lies deep inside it (a bed's middle is half
    its 1.4 m width, plus the robot radius and the margin, from the nearest such cell)."""
    approach_margin: float = 0.05
    """The approach point keeps the robot radius plus this from every cell the map does not show
    free [m]: not in a slot the robot fits into only by a hair of the map's resolution (behind a
    bed against a wall), where the map's error makes a bump likely."""
    skeleton_margin: float = 0.0
    """The free space is eroded by the robot radius plus this before it is skeletonised [m]; 0:
    the skeleton reaches wherever the map lets the robot's centre be (more cuts narrow doorways
    out of the graph: a 0.05 m margin left a bathroom of an EVAL house unreachable)."""
    simplify_tolerance: float = 0.15
    """Skeleton waypoints are dropped where the route stays within this of the skeleton [m]
    (Ramer-Douglas-Peucker), so the robot drives the Voronoi route, not its pixel staircase."""
    look_spacing: float = 0.25
    """A camera frame every this far of driving [m] (habitat's forward step): the frame clock."""


@dataclass(frozen=True)
class GoalSplit:
    """The goal text split into the hierarchy.

    Attributes
    ----------
    category : str
        One of :data:`~lognav.categories.OBJECT_CATEGORIES`.
    room : str or None
        A room type, or None where the goal names none (ObjectNav).
    how : str
        ``"parsed"`` (vocabulary look-ups of "the X in the Y" or of the whole text) or
        ``"tower"`` (text-tower similarity decided at least one level).
    """

    category: str
    room: str | None
    how: str


@dataclass
class SkeletonMap:
    """What every episode of a house plans on: the map's masks and its free space's skeleton graph.

    Attributes
    ----------
    occupancy : OccupancyMap
        The prior map (its frame: ``to_cells`` / ``to_world``).
    safe : (rows, cols) bool
        Observed-free cells farther than the robot radius from any cell not observed free: where
        the map lets the robot's centre be.
    approach : (rows, cols) bool
        :attr:`safe` eroded by the approach margin: where approach points may lie.
    passable : (rows, cols) bool
        Cells farther than the robot radius from any occupied cell (unknown allowed): where a
        straight segment joining a point to the skeleton may run (the robot's start may lie on
        floor the exploration did not see).
    unoccupied : (rows, cols) bool
        Cells not occupied: within the robot's own footprint at either end of a route, where the
        map's walls may lie a cell thicker than the true ones, only these are asked.
    pixels : (k, 2) int
        ``(row, col)`` of the skeleton pixels; graph node ``i`` is ``pixels[i]``.
    piece : (k,) int
        Connected skeleton piece of each pixel.
    graph : networkx.Graph
        Skeleton pixels, 8-neighbour edges with ``weight`` their length [m].
    tolerance : float
        Routes are simplified within this of the skeleton [m] (:attr:`HovsgConfig.simplify_tolerance`).
    """

    occupancy: OccupancyMap
    safe: np.ndarray
    approach: np.ndarray
    passable: np.ndarray
    unoccupied: np.ndarray
    pixels: np.ndarray
    piece: np.ndarray
    graph: nx.Graph
    tolerance: float = 0.15

    @classmethod
    def build(cls, occupancy: OccupancyMap, margin: float = 0.0, approach_margin: float = 0.05,
              tolerance: float = 0.15) -> "SkeletonMap":
        """The skeleton of ``occupancy``'s free space eroded by its robot radius plus ``margin`` [m],
        approach points ``approach_margin`` [m] clearer than the robot radius, routes simplified
        within ``tolerance`` [m]."""
        from skimage.morphology import skeletonize

        res, radius = occupancy.resolution, occupancy.config.agent_radius
        grid = occupancy.grid
        clearance = ndimage.distance_transform_edt(grid == FREE) * res  # to the nearest not-free cell [m]
        safe = clearance > radius
        approach = clearance > radius + approach_margin
        unoccupied = grid != OCCUPIED
        passable = ndimage.distance_transform_edt(unoccupied) * res > radius
        pixels = np.argwhere(skeletonize(clearance > radius + margin))
        index = np.full(grid.shape, -1, np.int64)
        index[pixels[:, 0], pixels[:, 1]] = np.arange(len(pixels))
        graph = nx.Graph()
        graph.add_nodes_from(range(len(pixels)))
        rows, cols = grid.shape
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):  # half of the 8 neighbours: every edge once
            r, c = pixels[:, 0] + dr, pixels[:, 1] + dc
            ok = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
            a, b = np.nonzero(ok)[0], index[r[ok], c[ok]]
            length = res * float(np.hypot(dr, dc))
            graph.add_weighted_edges_from((int(i), int(j), length) for i, j in zip(a[b >= 0], b[b >= 0]))
        piece = np.zeros(len(pixels), np.int64)
        for k, nodes in enumerate(nx.connected_components(graph)):
            piece[list(nodes)] = k
        return cls(occupancy, safe, approach, passable, unoccupied, pixels, piece, graph, float(tolerance))

    def cell(self, xy) -> tuple[int, int] | None:
        """``(row, col)`` of the world point ``xy`` (2,) [m], or None outside the map."""
        rc = self.occupancy.to_cells(np.asarray(xy, float).reshape(1, 2))[0]
        if not (0 <= rc[0] < self.safe.shape[0] and 0 <= rc[1] < self.safe.shape[1]):
            return None
        return int(rc[0]), int(rc[1])

    def end_mask(self, cells) -> np.ndarray:
        """(rows, cols) bool: :attr:`passable`, and :attr:`unoccupied` within the robot's footprint
        (plus a cell) round each of ``cells`` ((row, col) each): where segments at a route's ends may run."""
        radius_cells = int(np.ceil(self.occupancy.config.agent_radius / self.occupancy.resolution)) + 1
        return self.passable | (self.unoccupied & _discs(self.safe.shape, cells, radius_cells))

    def join(self, cell, piece: int | None = None) -> int | None:
        """The skeleton node nearest ``cell`` (of skeleton piece ``piece`` only, if given) that a
        straight segment on :meth:`end_mask` joins it to; None where none of the nearest few is."""
        d = np.hypot(self.pixels[:, 0] - cell[0], self.pixels[:, 1] - cell[1])
        if piece is not None:
            d = np.where(self.piece == piece, d, np.inf)
        mask = self.end_mask([cell])
        for i in np.argsort(d)[:_NEAREST_CHECKED]:
            if not np.isfinite(d[i]):
                break
            if line_clear(mask, cell, self.pixels[i]):
                return int(i)
        return None

    def plan(self, start_xy, target_xy, max_distance: float, within=None) -> tuple[np.ndarray | None, str]:
        """The static route from ``start_xy`` to the approach point of ``target_xy`` (2,) [m].

        The approach point is the :attr:`approach` cell nearest ``target_xy``, within
        ``max_distance`` [m] in the plane and inside ``within`` where any such cell is, that joins
        the start's skeleton piece (of the nearest :data:`_APPROACH_TRIED`). The route: start, the
        skeleton's shortest path between the two joining nodes, the approach point; simplified
        (:func:`_simplify`).

        Parameters
        ----------
        start_xy, target_xy : (2,) float, world frame [m]
        max_distance : float [m]
        within : shapely geometry, optional
            World frame [m]: the goal's region (its polygon a little grown), so that the approach
            point is not the other side of the wall the object stands against.

        Returns
        -------
        route : (n, 2) float, world frame [m], or None
            Waypoints, the robot's start first.
        why : str
            Why there is no route (empty with one).
        """
        import shapely

        start_cell = self.cell(start_xy)
        if start_cell is None:
            return None, "the start lies outside the map"
        s = self.join(start_cell) if len(self.pixels) else None
        if s is None:
            return None, "the start joins no skeleton node by a straight segment the map shows clear"
        cells = np.argwhere(self.approach)
        xy = self.occupancy.to_world(cells)
        d = np.linalg.norm(xy - np.asarray(target_xy, float)[:2], axis=1)
        near = np.nonzero(d <= max_distance)[0]
        if within is not None:
            inside = near[shapely.contains_xy(within, xy[near, 0], xy[near, 1])]
            near = inside if len(inside) else near
        if not len(near):
            return None, f"no free cell of the map within {max_distance} m of the goal"
        for k in near[np.argsort(d[near])][:_APPROACH_TRIED]:
            goal_cell = (int(cells[k, 0]), int(cells[k, 1]))
            g = self.join(goal_cell, piece=int(self.piece[s]))
            if g is not None:
                break
        else:
            return None, "no free cell near the goal joins the start's piece of the skeleton"
        nodes = nx.shortest_path(self.graph, s, g, weight="weight")
        chain = np.vstack([np.asarray(start_cell)[None], self.pixels[nodes], np.asarray(goal_cell)[None]])
        # shortcuts keep to the map's safe cells, and near the ends where the joining segments may
        # run (floor the exploration did not see, the robot's own footprint)
        mask = self.safe | (self.end_mask([start_cell, goal_cell]) & _discs(self.safe.shape, (start_cell, goal_cell), 6))
        out = self.occupancy.to_world(chain[_simplify(chain, mask, self.occupancy.resolution, self.tolerance)])
        out[0] = np.asarray(start_xy, float)[:2]  # from where the robot stands, not its cell's centre
        return out, ""


def _discs(shape, cells, radius_cells: int) -> np.ndarray:
    """(rows, cols) bool: squares of ``2 * radius_cells + 1`` cells round ``cells`` ((row, col) each)."""
    mask = np.zeros(shape, bool)
    for r, c in cells:
        r0, r1, c0, c1 = max(r - radius_cells, 0), r + radius_cells + 1, max(c - radius_cells, 0), c + radius_cells + 1
        mask[r0:r1, c0:c1] = True
    return mask


def _simplify(cells: np.ndarray, mask: np.ndarray, resolution: float, tolerance: float) -> np.ndarray:
    """Indices of ``cells`` (n, 2) int kept by Ramer-Douglas-Peucker within ``tolerance`` [m]; a
    span is shortcut only where its straight segment stays on ``mask``. First and last kept."""
    n = len(cells)
    if n <= 2:
        return np.arange(n)
    keep = np.zeros(n, bool)
    keep[[0, n - 1]] = True
    stack = [(0, n - 1)]
    pts = cells.astype(float)
    tol = tolerance / resolution  # [cells]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        a, b = pts[i], pts[j]
        ab = b - a
        length = float(np.hypot(*ab))
        rel = pts[i + 1:j] - a
        if length < 1e-9:
            dev = np.hypot(rel[:, 0], rel[:, 1])
        else:
            dev = np.abs(ab[0] * rel[:, 1] - ab[1] * rel[:, 0]) / length
        k = int(np.argmax(dev))
        if dev[k] <= tol and line_clear(mask, cells[i], cells[j]):
            continue
        m = i + 1 + k
        keep[m] = True
        stack += [(i, m), (m, j)]
    return np.nonzero(keep)[0]


def split_goal(text: str, encoder, any_instance: bool = False) -> GoalSplit:
    """Split a goal text into ``(category, room)``: what HOV-SG's LLM does, without one.

    Parameters
    ----------
    text : str
        ``"chair"``, ``"the chair in the bedroom"``, or any phrase.
    encoder : lognav.encoders.Encoder
        The text tower (``encode_text``: unit rows), for what the vocabulary does not know.
    any_instance : bool
        ObjectNav: no room is read.

    Returns
    -------
    GoalSplit
    """
    parsed = _IN_THE.match(text.lower())
    object_words = parsed.group("object") if parsed else text.lower().strip()
    object_words = re.sub(r"^(?:the|a|an)\s+", "", object_words)
    how = "parsed"
    try:
        category = object_category(object_words)
    except UnknownCategoryError:  # the category caption nearest the words, in caption form ("a ...")
        how = "tower"
        cos = encoder.encode_text([caption(c) for c in OBJECT_CATEGORIES]) @ encoder.encode_text([caption(object_words)])[0]
        category = OBJECT_CATEGORIES[int(np.argmax(cos))]
    if any_instance:
        return GoalSplit(category, None, how)
    if parsed:
        room_words = parsed.group("room")
        try:
            return GoalSplit(category, region_type(room_words), how)
        except UnknownCategoryError:  # a room was named: the room type nearest its words
            cos = encoder.encode_text([f"the {r}" for r in REGION_TYPES]) @ encoder.encode_text([f"the {room_words}"])[0]
            return GoalSplit(category, REGION_TYPES[int(np.argmax(cos))], "tower")
    # no "in the": a room only where a room caption explains the text better than the bare object's
    cos = encoder.encode_text([caption(category)] + [caption(category, r) for r in REGION_TYPES]) @ encoder.encode_text([text])[0]
    best = int(np.argmax(cos[1:]))
    if cos[1 + best] > cos[0]:
        return GoalSplit(category, REGION_TYPES[best], "tower")
    return GoalSplit(category, None, how)


class HovsgRunner:
    """HOV-SG for one house, as an :class:`~lognav.baselines.EpisodeRunner`; the map and its
    skeleton graph load on the first episode and serve every episode after.

    Parameters
    ----------
    context : HouseContext
        ``prior_map`` must be given (the harness passes the exploration map).
    config : HovsgConfig, optional
    """

    def __init__(self, context: HouseContext, config: HovsgConfig | None = None):
        if context.prior_map is None:
            raise ValueError("HOV-SG navigates on the map of a complete prior scan: give HouseContext.prior_map")
        self.context, self.config = context, config or HovsgConfig()
        self.encoder = context.encoder
        self._tracks: list | None = None
        self._topo: TopoGraph | None = None
        self._skeleton: SkeletonMap | None = None
        self.skeleton_builds = 0
        """How often the skeleton graph was built (once per house)."""
        self.last: dict = {}
        """The last episode's split, chosen track, region and route, for inspection."""

    # -- the map, once per house --------------------------------------------------------------------
    def _load(self) -> None:
        if self._skeleton is not None:
            return
        bundle = self.context.prior_map().bundle
        self._tracks = list(bundle.tracks)
        self._topo = TopoGraph.from_dict(bundle.graph)
        cfg = self.config
        self._skeleton = SkeletonMap.build(bundle.occupancy, cfg.skeleton_margin, cfg.approach_margin,
                                           cfg.simplify_tolerance)
        self.skeleton_builds += 1

    @property
    def skeleton(self) -> SkeletonMap:
        """The house's skeleton graph (built on first use)."""
        self._load()
        return self._skeleton

    # -- the descent --------------------------------------------------------------------------------
    def _rooms(self, split: GoalSplit, text: str) -> list[str]:
        """Region ids of the split's room type; where the house has none, of the present type whose
        caption is nearest the goal text."""
        topo = self._topo
        typed = {rid: topo.graph.nodes[rid].get("room_type") or "" for rid in topo.region_ids}
        chosen = [rid for rid, t in typed.items() if t == split.room]
        if chosen or not any(typed.values()):
            return chosen
        present = sorted({t for t in typed.values() if t})
        cos = self.encoder.encode_text([caption(split.category, t) for t in present]) @ self.encoder.encode_text([text])[0]
        best = present[int(np.argmax(cos))]
        return [rid for rid, t in typed.items() if t == best]

    def _region_shape(self, region: str | None):
        """The region's polygon grown by :data:`_REGION_GROWTH` (shapely), or None."""
        if region is None:
            return None
        from shapely.geometry import Polygon

        return Polygon(self._topo.graph.nodes[region]["polygon"]).buffer(_REGION_GROWTH)

    def descend(self, goal: Goal) -> tuple[GoalSplit, dict | None, str | None]:
        """The goal's split, the track it descends to (None: no track of its category) and that
        track's region id (None where it lies in no region)."""
        self._load()
        split = split_goal(goal.text, self.encoder, goal.any_instance)
        candidates = [tr for tr in self._tracks if tr["label"] == split.category]
        if not candidates:
            return split, None, None
        regions = [self._topo.region_of(np.asarray(tr["centroid"], float)[:2]) for tr in candidates]

        def best(pairs):
            return max(pairs, key=lambda p: (p[0]["confidence"], p[0].get("n_views", 0)))

        pairs = list(zip(candidates, regions))
        if split.room is not None:
            rooms = set(self._rooms(split, goal.text))
            inside = [p for p in pairs if p[1] in rooms]
            if inside:
                return (split, *best(inside))
        return (split, *best(pairs))

    # -- an episode ---------------------------------------------------------------------------------
    def run_episode(self, env: Env, goal: Goal, start: Pose2D) -> EpisodeReport:
        """One episode: descend, plan once on the skeleton, drive the plan, stop (or get stuck)."""
        if goal.text is None:
            raise ValueError(f"HOV-SG takes text goals; the {goal.task} goal has none (an image goal?)")
        t0 = time.perf_counter()
        self._clock: list[float] = []
        self._frames = 0
        result = env.reset(start)
        split, track, region = self.descend(goal)
        self.last = {"split": split, "track": track, "region": region, "route": None}

        def report(outcome, reason, failure, collision=False):
            troubles = {"collision": 1} if collision else {}
            execution = execution_counts(self._frames, np.diff(self._clock), troubles=troubles,
                                         planner_calls={"skeleton": 0 if track is None else 1})
            p_end = None if track is None else [round(float(v), 3) for v in track["centroid"]]
            conf = None if track is None else round(float(track["confidence"]), 4)
            return EpisodeReport(outcome, reason, failure, p_end, execution, round(time.perf_counter() - t0, 3), conf)

        if track is None:
            env.step(Stop("not_found"))
            return report("error", f"no object of the map is a {split.category}", "not_found")
        centroid = np.asarray(track["centroid"], float)[:2]
        route, why = self.skeleton.plan(result.pose.xy, centroid, self.config.approach_distance, self._region_shape(region))
        self.last["route"] = route
        if route is None:
            env.step(Stop("plan_failed"))
            return report("error", why, "plan_failed")
        status, result = self._drive(env, route, result)
        if status == "stuck":
            env.step(Stop("stuck"))
            return report("error", "the base was blocked on the static path (no local planner, no replanning)",
                          "stuck", collision=True)
        if status == "timeout":
            return report("error", "frame limit on the static path", "timeout")
        d = centroid - result.pose.xy
        if np.linalg.norm(d) > 1e-6:
            result = env.step(SetHeading(float(np.arctan2(d[1], d[0]))))  # face the object, as an approach ends
        if not result.done:
            env.step(Stop("arrived"))
        where = "" if region is None else f" in {region}"
        return report("arrived", f"stopped at the {split.category}{where} the graph descended to", None)

    def _drive(self, env: Env, route: np.ndarray, result: StepResult) -> tuple[str, StepResult]:
        """Drive ``route`` (n, 2) [m] segment by segment, a ``Look`` every ``look_spacing`` of
        driving; returns ``("arrived" | "stuck" | "timeout", the last result)``."""
        spacing = self.config.look_spacing
        to_look = spacing  # driving left before the next frame [m]
        for wp in route[1:]:
            while True:
                here = result.pose.xy
                delta = wp - here
                dist = float(np.linalg.norm(delta))
                if dist < 1e-6:
                    break
                step = min(dist, to_look)
                result = env.step(MoveTo(tuple(here + delta * (step / dist))))
                if result.blocked:
                    return "stuck", result
                if result.done:
                    return "timeout", result
                to_look -= step
                if to_look <= 1e-9:
                    to_look = spacing
                    result = env.step(Look())
                    if result.observation is not None:
                        self._frames += 1
                        self._clock.append(time.perf_counter())
                    if result.done:
                        return "timeout", result
        return "arrived", result


def make(context: HouseContext) -> HovsgRunner:
    """The registry's factory: HOV-SG for one house (``context.config``: a :class:`HovsgConfig` or None)."""
    return HovsgRunner(context, context.config)


__all__ = ["GoalSplit", "HovsgConfig", "HovsgRunner", "SkeletonMap", "make", "split_goal"]
