"""The agent's actions (skills) and the validation of a chosen action.

An action is a name from :data:`ACTIONS` and, for some, arguments; no model output is ever
executed as code: :func:`validate_action` turns whatever a backend answered into one of these
names or raises :class:`ActionError`.
"""

from __future__ import annotations

import json
import re

from ..errors import LognavError

ACTIONS = {
    "explore": "explore the house with the frontier policy (no map yet)",
    "build_map": "build the scene memory (occupancy, graph G, neural field) from the exploration",
    "plan": "turn the instruction into a goal point p_end and plan a route over G",
    "navigate": "follow the plan: local planner on live depth, segment by segment",
    "replan_local": "re-plan the current segment on the live map (the grid planner drives a while)",
    "replan_global": "mark the current entrance blocked and plan a new route over G",
    "report_error": "stop and report that the task cannot be completed, with the reason",
    "done": "stop: the robot has arrived",
}
"""Action name -> what it does (the context's list of available skills, O)."""


class ActionError(LognavError, ValueError):
    """A backend's answer that is not one of the allowed actions."""


def validate_action(answer, allowed) -> str:
    """The action named by ``answer`` if it is in ``allowed``.

    Parameters
    ----------
    answer : str or dict
        A dict with ``"action"``, a JSON object text with it, or a bare action name (surrounding
        text, quotes and case tolerated: the first allowed name that appears as a word wins).
    allowed : iterable of str

    Raises
    ------
    ActionError
        If no allowed action can be read from it.
    """
    allowed = list(allowed)
    if isinstance(answer, dict):
        name = answer.get("action")
        if isinstance(name, str) and name.strip().lower() in allowed:
            return name.strip().lower()
        raise ActionError(f"action {name!r} is not one of the allowed {allowed}")
    if not isinstance(answer, str):
        raise ActionError(f"answer of type {type(answer).__name__} is not an action")
    text = answer.strip()
    try:
        obj = json.loads(text)
        if isinstance(obj, dict):
            return validate_action(obj, allowed)
    except (json.JSONDecodeError, ActionError):
        pass
    words = re.findall(r"[a-z_]+", text.lower())
    for w in words:
        if w in allowed:
            return w
    raise ActionError(f"no allowed action in the answer {text[:80]!r} (allowed: {allowed})")
