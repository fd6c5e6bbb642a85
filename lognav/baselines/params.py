"""The peers' parameters chosen on TUNE houses (``data/peer_params.json``), applied by their factories.

:mod:`lognav.eval.peer_tuning` searches each peer's few parameters on TUNE houses and writes the
choice; a peer's ``make(context)`` starts from its config class's defaults, applies the chosen
values (:func:`tuned_config`), unless the caller gives a config of its own
(``HouseContext.config``). A missing file means the defaults (a fresh search not run yet).
"""

from __future__ import annotations

import json
from dataclasses import fields, is_dataclass, replace
from functools import lru_cache
from pathlib import Path

from ..errors import UsageError

PARAMS_PATH = Path(__file__).resolve().parents[2] / "data" / "peer_params.json"
"""The shipped choice."""


def with_params(config, params: dict):
    """``config`` (a frozen dataclass) with ``params`` set; dotted names reach nested configs
    (``{"detector.threshold": 0.6}``).

    Raises
    ------
    UsageError
        A name the config has no field for.
    """
    out = config
    for name, value in params.items():
        head, _, rest = name.partition(".")
        if not is_dataclass(out) or head not in {f.name for f in fields(out)}:
            raise UsageError(f"{type(config).__name__} has no parameter {name!r}")
        out = replace(out, **{head: with_params(getattr(out, head), {rest: value}) if rest else value})
    return out


@lru_cache(maxsize=4)
def _chosen(path: str) -> dict:
    p = Path(path)
    if not p.is_file():
        return {}
    return {k: v["chosen"] for k, v in json.loads(p.read_text()).get("methods", {}).items()}


def config_class(name: str):
    """The config dataclass of registered method ``name`` (the ``...Config`` its module defines)."""
    import importlib

    from . import get_method

    module = importlib.import_module(get_method(name).factory.__module__)
    return next(v for k, v in vars(module).items() if k.endswith("Config") and isinstance(v, type)
                and v.__module__ == module.__name__)


def tuned_config(name: str, config_class, path=None):
    """``config_class()`` with the parameters chosen for method ``name`` on TUNE houses applied."""
    return with_params(config_class(), _chosen(str(path or PARAMS_PATH)).get(name, {}))


__all__ = ["PARAMS_PATH", "config_class", "tuned_config", "with_params"]
