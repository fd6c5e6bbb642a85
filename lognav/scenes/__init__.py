"""Scenes: the house model (rooms, walls, doors, objects), procedural houses, the ProcTHOR importer,
labelled meshes (export and a user's own), and the ground-truth navigable grid with geodesics.

Usage::

    from lognav.scenes import generate_house, load_procthor, NavGrid
    scene = generate_house(10000)           # a seeded procedural house (evaluation range)
    home = generate_home(10000)             # a realistic home: closets, en-suites, open plan
    scene = generate(10000, "homes")        # the same, by generator name (lognav.scenes.generators)
    grid = NavGrid(scene)                   # traversable cells for the agent, geodesic distances
"""

from .mesh_io import export_mesh, load_user_scene
from .model import Door, Room, Scene, SceneObject, Wall
from .generators import GENERATORS, generate
from .homes import HomeConfig, generate_home
from .navigability import AgentConfig, NavGrid
from .procedural import HouseConfig, generate_house
from .procthor import load_procthor, procthor_houses, scene_from_procthor

__all__ = [
    "GENERATORS", "AgentConfig", "Door", "HomeConfig", "HouseConfig", "NavGrid", "Room", "Scene", "SceneObject",
    "Wall", "export_mesh", "generate", "generate_home", "generate_house", "load_procthor", "load_user_scene", "procthor_houses", "scene_from_procthor",
]
