"""Shared fixtures: small scenes built once per test session."""

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

import numpy as np
import pytest

from lognav.scenes.model import Room, Scene, Wall


@pytest.fixture(scope="session")
def small_house():
    """A 5-room procedural house (evaluation seed range)."""
    from lognav.scenes.procedural import generate_house

    return generate_house(10_000, n_rooms=5)


@pytest.fixture(scope="session")
def small_grid(small_house):
    from lognav.scenes.navigability import NavGrid

    return NavGrid(small_house)


def box_room_scene(width=6.0, depth=4.0, objects=()):
    """One rectangular room [0, width] x [0, depth] closed by four 0.1 m walls on its outline."""
    corners = [(0, 0), (width, 0), (width, depth), (0, depth)]
    walls = [Wall(f"w{i}", corners[i], corners[(i + 1) % 4]) for i in range(4)]
    return Scene("box", [Room("r", "living room", corners)], walls, [], list(objects))


def l_corridor_scene():
    """An L-shaped hallway: a 6 x 1 m leg along x and a 1 x 6 m leg along y sharing the corner square."""
    outline = [(0, 0), (6, 0), (6, 1), (1, 1), (1, 6), (0, 6)]
    walls = [Wall(f"w{i}", outline[i], outline[(i + 1) % len(outline)]) for i in range(len(outline))]
    return Scene("L", [Room("r", "hallway", outline)], walls, [], [])


@pytest.fixture
def rng():
    return np.random.default_rng(0)
