"""One config tree: every config dataclass has a default in lognav.configs, a docstring per field,
and the variants are ``replace`` entries of a default."""

import ast
import dataclasses
from pathlib import Path

from lognav import configs

LOGNAV = Path(__file__).resolve().parent.parent / "lognav"


def test_every_config_class_is_in_the_registry():
    defined = set()
    for path in LOGNAV.rglob("*.py"):
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.ClassDef) and node.name.endswith("Config"):
                defined.add(node.name)
    registered = {type(v).__name__ for v in configs.DEFAULTS.values()}
    assert defined <= registered | {"Embodiment"}, f"configs missing from lognav.configs.DEFAULTS: {defined - registered}"
    assert {t.__name__ for t in configs.CONFIG_TYPES} >= defined


def test_every_field_has_a_docstring():
    for cls in configs.CONFIG_TYPES:
        source = ast.parse(Path(__import__(cls.__module__, fromlist=["x"]).__file__).read_text())
        node = next(n for n in ast.walk(source) if isinstance(n, ast.ClassDef) and n.name == cls.__name__)
        body = node.body
        for i, stmt in enumerate(body):
            if isinstance(stmt, ast.AnnAssign):
                nxt = body[i + 1] if i + 1 < len(body) else None
                documented = isinstance(nxt, ast.Expr) and isinstance(getattr(nxt, "value", None), ast.Constant)
                assert documented, f"{cls.__name__}.{stmt.target.id} has no docstring"


def test_configs_nest_and_variants_replace_defaults():
    mapping = configs.DEFAULTS["mapping"]
    assert isinstance(mapping.field, type(configs.DEFAULTS["field"]))
    assert configs.DEFAULTS["agent"].radius == configs.EMBODIMENT.radius == configs.DEFAULTS["occupancy"].agent_radius
    for name, variant in configs.FIELD_CONFIGS.items():
        assert dataclasses.is_dataclass(variant) and type(variant) is type(configs.DEFAULTS["field"]), name
