"""Evaluation: episodes (ObjectNav, InstanceNav by text or image), goal localization, and the
metrics (success, SR, SPL, SoftSPL) with their sources.

Usage::

    from lognav.eval import make_episodes, spl
    episodes = make_episodes(scene, "objectnav", 20, seed=0)
"""

from .episodes import Episode, EpisodeSet, make_episodes
from .localization import evaluate_localization, localization_rate
from .metrics import soft_spl, spl, success, success_rate

__all__ = ["Episode", "EpisodeSet", "evaluate_localization", "localization_rate", "make_episodes", "soft_spl", "spl",
           "success", "success_rate"]
