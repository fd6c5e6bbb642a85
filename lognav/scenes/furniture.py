"""Parametric furniture meshes, recognisable by shape.

Each builder returns parts in the object's local frame (origin at the centre of the bottom face,
``+y`` the object's front, ``+z`` up) scaled to the object's ``size = (width, depth, height)``.
A part is ``(trimesh.Trimesh, shade)``; ``shade`` multiplies the object's base colour so parts of
one object are told apart without the colour saying which category it is.
"""

from __future__ import annotations

import numpy as np
import trimesh

Part = tuple[trimesh.Trimesh, float]


def _box(extents, center) -> trimesh.Trimesh:
    return trimesh.creation.box(extents=extents, transform=trimesh.transformations.translation_matrix(center))


def _cyl(radius, height, center, sections=12) -> trimesh.Trimesh:
    return trimesh.creation.cylinder(
        radius=radius, height=height, sections=sections,
        transform=trimesh.transformations.translation_matrix(center),
    )


def _legs(w, d, h, thickness, rng, inset=0.0) -> list[Part]:
    round_legs = rng.random() < 0.5
    parts = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            c = (sx * (w / 2 - thickness / 2 - inset), sy * (d / 2 - thickness / 2 - inset), h / 2)
            leg = _cyl(thickness / 2, h, c, 8) if round_legs else _box((thickness, thickness, h), c)
            parts.append((leg, 0.7))
    return parts


def chair(w, d, h, rng) -> list[Part]:
    """Four legs, a seat at ~45% of the height and a back at the rear."""
    seat_h = h * rng.uniform(0.45, 0.52)
    seat_t = 0.05
    parts = _legs(w, d, seat_h - seat_t, 0.04, rng)
    parts.append((_box((w, d, seat_t), (0, 0, seat_h - seat_t / 2)), 1.0))
    back_t = 0.05
    if rng.random() < 0.5:  # solid back
        parts.append((_box((w, back_t, h - seat_h), (0, -d / 2 + back_t / 2, (h + seat_h) / 2)), 0.9))
    else:  # two posts and a top rail
        for sx in (-1, 1):
            parts.append((_box((0.04, back_t, h - seat_h), (sx * (w / 2 - 0.02), -d / 2 + back_t / 2, (h + seat_h) / 2)), 0.8))
        parts.append((_box((w, back_t, 0.12), (0, -d / 2 + back_t / 2, h - 0.06)), 0.9))
    return parts


def couch(w, d, h, rng) -> list[Part]:
    """A base, a back along the rear, two arms and two or three seat cushions."""
    base_h = h * 0.35
    arm_w = rng.uniform(0.12, 0.2)
    arm_h = h * rng.uniform(0.65, 0.75)
    back_d = d * 0.25
    parts = [(_box((w, d, base_h), (0, 0, base_h / 2)), 0.8)]
    parts.append((_box((w, back_d, h - base_h), (0, -d / 2 + back_d / 2, (h + base_h) / 2)), 1.0))
    for sx in (-1, 1):
        parts.append((_box((arm_w, d, arm_h), (sx * (w / 2 - arm_w / 2), 0, arm_h / 2)), 0.9))
    n = int(rng.integers(2, 4))
    inner = w - 2 * arm_w
    cush_h = h * 0.15
    for i in range(n):
        cx = -inner / 2 + inner * (i + 0.5) / n
        parts.append((_box((inner / n * 0.96, d - back_d, cush_h), (cx, back_d / 2, base_h + cush_h / 2)), 1.1))
    return parts


def bed(w, d, h, rng) -> list[Part]:
    """A frame, a mattress, a headboard at the rear and pillows at the head."""
    frame_h = h * rng.uniform(0.25, 0.32)
    mat_h = h * 0.2
    head_h = h
    parts = [(_box((w, d, frame_h), (0, 0, frame_h / 2)), 0.7)]
    parts.append((_box((w * 0.96, d * 0.95, mat_h), (0, 0.01, frame_h + mat_h / 2)), 1.15))
    parts.append((_box((w, 0.06, head_h), (0, -d / 2 + 0.03, head_h / 2)), 0.6))
    n = 1 if w < 1.2 else 2
    for i in range(n):
        cx = -w / 2 + w * (i + 0.5) / n
        parts.append((_box((w / n * 0.8, 0.35, 0.12), (cx, -d / 2 + 0.3, frame_h + mat_h + 0.06)), 1.25))
    return parts


def toilet(w, d, h, rng) -> list[Part]:
    """A bowl on a pedestal in front, a seat ring and a tank at the rear."""
    seat_h = h * 0.5
    tank_d = d * 0.25
    bowl_r = min(w, d - tank_d) / 2 * 0.95
    bowl_cy = -d / 2 + tank_d + bowl_r
    ped = _cyl(bowl_r * 0.55, seat_h * 0.6, (0, bowl_cy, seat_h * 0.3))
    bowl = _cyl(bowl_r, seat_h * 0.45, (0, bowl_cy, seat_h * 0.775))
    seat = _cyl(bowl_r * 1.02, 0.03, (0, bowl_cy, seat_h + 0.015))
    tank = _box((w, tank_d, h - seat_h * 0.6), (0, -d / 2 + tank_d / 2, (h + seat_h * 0.6) / 2))
    return [(ped, 1.0), (bowl, 1.0), (seat, 0.85), (tank, 0.95)]


def tv(w, d, h, rng) -> list[Part]:
    """A thin screen on a neck and a flat stand."""
    screen_h = h * rng.uniform(0.6, 0.75)
    screen_t = min(0.06, d * 0.6)
    neck_h = h - screen_h
    parts = [(_box((w * 0.4, d, 0.03), (0, 0, 0.015)), 0.7)]
    parts.append((_box((0.06, 0.04, neck_h), (0, 0, neck_h / 2)), 0.7))
    parts.append((_box((w, screen_t, screen_h), (0, 0, neck_h + screen_h / 2)), 0.9))
    # the glass: a dark panel just in front of the bezel
    parts.append((_box((w * 0.94, 0.005, screen_h * 0.9), (0, screen_t / 2 + 0.0025, neck_h + screen_h / 2)), 0.25))
    return parts


def potted_plant(w, d, h, rng) -> list[Part]:
    """A tapered pot and a cluster of foliage balls."""
    pot_h = h * rng.uniform(0.3, 0.4)
    r = min(w, d) / 2
    pot = trimesh.creation.cone(radius=r * 0.75, height=pot_h * 2.2, sections=12)
    pot = pot.slice_plane((0, 0, pot_h), (0, 0, -1), cap=True)
    pot.apply_transform(trimesh.transformations.rotation_matrix(np.pi, (1, 0, 0)))
    pot.apply_translation((0, 0, pot_h))
    parts = [(pot, 0.8)]
    n = int(rng.integers(4, 7))
    fol_h = h - pot_h
    for _ in range(n):
        rr = r * rng.uniform(0.35, 0.55)
        c = (rng.uniform(-r, r) * 0.4, rng.uniform(-r, r) * 0.4, pot_h + rng.uniform(rr, max(rr, fol_h - rr)))
        ball = trimesh.creation.icosphere(subdivisions=1, radius=rr)
        ball.apply_translation(c)
        parts.append((ball, 1.1))
    return parts


def sink(w, d, h, rng) -> list[Part]:
    """A vanity cabinet, a basin recessed into its top and a tap."""
    cab_h = h * 0.8
    basin_h = h * 0.1
    parts = [(_box((w, d, cab_h), (0, 0, cab_h / 2)), 0.85)]
    parts.append((_cyl(min(w, d) * 0.35, basin_h, (0, d * 0.05, cab_h + basin_h / 2)), 1.2))
    parts.append((_cyl(0.02, h - cab_h, (0, -d / 2 + 0.06, cab_h + (h - cab_h) / 2), 8), 0.5))
    return parts


def table(w, d, h, rng) -> list[Part]:
    """A top slab on four legs."""
    top_t = 0.04
    parts = _legs(w, d, h - top_t, 0.05, rng, inset=0.03)
    parts.append((_box((w, d, top_t), (0, 0, h - top_t / 2)), 1.0))
    return parts


def cabinet(w, d, h, rng) -> list[Part]:
    """A closed box on a plinth with door handles on the front."""
    plinth = 0.08
    parts = [(_box((w * 0.96, d * 0.96, plinth), (0, 0, plinth / 2)), 0.6)]
    parts.append((_box((w, d, h - plinth), (0, 0, plinth + (h - plinth) / 2)), 1.0))
    n = max(1, int(round(w / 0.5)))
    for i in range(n):
        cx = -w / 2 + w * (i + 0.5) / n
        parts.append((_box((0.02, 0.03, 0.15), (cx + 0.1, d / 2 + 0.015, h * 0.7)), 0.4))
    return parts


def shelf(w, d, h, rng) -> list[Part]:
    """Two side panels, a back and open horizontal boards."""
    t = 0.03
    parts = [(_box((t, d, h), (sx * (w / 2 - t / 2), 0, h / 2)), 0.9) for sx in (-1, 1)]
    parts.append((_box((w, 0.01, h), (0, -d / 2 + 0.005, h / 2)), 0.7))
    n = int(rng.integers(3, 6))
    for i in range(n):
        z = t / 2 + (h - t) * i / (n - 1)
        parts.append((_box((w - 2 * t, d, t), (0, 0, z)), 1.0))
    return parts


BUILDERS = {
    "chair": chair, "couch": couch, "bed": bed, "toilet": toilet, "tv": tv,
    "potted plant": potted_plant, "sink": sink, "table": table, "cabinet": cabinet, "shelf": shelf,
}
"""Category -> builder ``f(width, depth, height, rng) -> list of (mesh, shade)``."""


def object_parts(category: str, size, style_seed: int) -> list[Part]:
    """Parts of one object in its local frame.

    Parameters
    ----------
    category : str
        An object category.
    size : (3,) float [m]
        ``(width, depth, height)``.
    style_seed : int
        Seed of the shape variation.
    """
    w, d, h = (float(v) for v in size)
    rng = np.random.default_rng(style_seed)
    return BUILDERS[category](w, d, h, rng)
