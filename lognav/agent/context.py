"""The agent's context {B, I, M, P, T, S, O, A} as structured JSON (the paper's prompt layout).

B background (robot, task rules), I instruction, M map (regions and entrances of G, what was
found blocked), P planning history, T trajectory, S status, O available skills, A the action
(filled by the backend). Every field is plain JSON, so any backend -- the rules, a local model or
a chat server -- reads the same thing, and the decision log stores it as it was.
"""

from __future__ import annotations

import numpy as np

from ..embodiment import EMBODIMENT
from .actions import ACTIONS

BACKGROUND = {
    "robot": {"radius_m": EMBODIMENT.radius, "height_m": EMBODIMENT.height, "sensor": "RGB-D camera"},
    "task": "reach the goal of the instruction and stop within 1 m of it; report an error if it cannot be reached",
    "rules": ["choose exactly one action from O", "after trouble, replan locally first, then globally, then report an error",
              "answer with JSON {\"action\": NAME, \"reason\": TEXT}"],
}


def map_summary(graph, blocked_entrances=()) -> dict:
    """M: regions (id, type, area) and entrances (id, regions, width, blocked) of G, or ``None``."""
    if graph is None:
        return {"available": False}
    regions = [{"id": r, "type": graph.graph.nodes[r].get("room_type"), "area_m2": round(float(graph.graph.nodes[r].get("area", 0.0)), 1)}
               for r in graph.region_ids]
    entrances = [{"id": e, "regions": list(graph.graph.nodes[e]["regions"]), "width_m": round(float(graph.graph.nodes[e]["width"]), 2),
                  "blocked": e in blocked_entrances} for e in graph.entrance_ids]
    return {"available": True, "regions": regions, "entrances": entrances}


def build_context(instruction: dict, graph, status: dict, plans: list, trajectory: np.ndarray, allowed, actions_taken: list,
                  blocked_entrances=()) -> dict:
    """The context of one decision.

    Parameters
    ----------
    instruction : dict, I (``text``, ``has_image``, ``point``)
    graph : TopoGraph or None
    status : dict, S (last event, segment, retry counts, step budget left)
    plans : list of dict, P (each :meth:`GlobalPlan.to_dict` plus why it was made)
    trajectory : (n, 2) float [m], T (positions so far; the last few are kept)
    allowed : iterable of str, O (the actions available now)
    actions_taken : list of str, the earlier actions (A of earlier decisions)
    """
    traj = np.asarray(trajectory, float).reshape(-1, 2)
    length = float(np.linalg.norm(np.diff(traj, axis=0), axis=1).sum()) if len(traj) > 1 else 0.0
    return {
        "B": BACKGROUND,
        "I": instruction,
        "M": map_summary(graph, blocked_entrances),
        "P": plans[-3:],
        "T": {"recent_positions": np.round(traj[-5:], 2).tolist(), "path_length_m": round(length, 2)},
        "S": status,
        "O": {name: ACTIONS[name] for name in allowed},
        "A": {"previous": actions_taken[-8:], "next": None},
    }
