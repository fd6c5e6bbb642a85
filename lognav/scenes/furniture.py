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


def _slab(lo, hi) -> trimesh.Trimesh:
    """A box between the corners ``lo`` and ``hi``."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return _box(np.maximum(np.abs(hi - lo), 1e-4), (lo + hi) / 2)


def _rod(axis, radius, length, center, sections=12) -> trimesh.Trimesh:
    """A cylinder along ``axis`` ("x" or "y") centred at ``center``."""
    m = trimesh.creation.cylinder(radius=radius, height=length, sections=sections)
    m.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (0, 1, 0) if axis == "x" else (1, 0, 0)))
    m.apply_translation(center)
    return m


def _disc_y(rx, rz, thickness, center, sections=16) -> trimesh.Trimesh:
    """An elliptic disc facing ``+y`` (half axes ``rx`` across, ``rz`` up)."""
    m = _rod("y", 1.0, thickness, (0, 0, 0), sections)
    m.apply_scale((rx, 1.0, rz))
    m.apply_translation(center)
    return m


def _blob(extents, center) -> trimesh.Trimesh:
    """A rounded lump: a coarse icosphere stretched to fill the box ``extents`` at ``center``."""
    m = trimesh.creation.icosphere(subdivisions=1)
    m.apply_scale(np.asarray(extents, float) / m.extents)
    m.apply_translation(np.asarray(center, float) - m.bounds.mean(0))
    return m


def _fit(parts, w, d, h) -> list[Part]:
    """``parts`` squeezed into the size box where they stick out of it (an odd size); else unchanged.

    A part that an odd size turned inside out (a negative extent) is turned right side out.
    """
    for m, _ in parts:
        if m.volume < 0:
            m.invert()
    v = np.concatenate([m.vertices for m, _ in parts])
    lo, hi = v.min(0), v.max(0)
    b0, b1 = np.array([-w / 2, -d / 2, 0.0]), np.array([w / 2, d / 2, h])
    if np.all(lo >= b0 - 1e-9) and np.all(hi <= b1 + 1e-9):
        return parts
    t0, t1 = np.clip(lo, b0, b1), np.clip(hi, b0, b1)
    scale = np.where(hi - lo > 1e-12, (t1 - t0) / np.maximum(hi - lo, 1e-12), 1.0)
    m4 = np.diag([*scale, 1.0])
    m4[:3, 3] = t0 - lo * scale
    for m, _ in parts:
        m.apply_transform(m4)
    return parts


def _strut(p0, p1, radius, sections=8, square=False) -> trimesh.Trimesh:
    """A leg from ``p0`` up to ``p1`` with horizontal ends (a sheared prism, so it may splay)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    dz = p1[2] - p0[2]
    if square:
        m = trimesh.creation.box(extents=(2 * radius, 2 * radius, dz))
    else:
        m = trimesh.creation.cylinder(radius=radius, height=dz, sections=sections)
    m.apply_translation((0, 0, dz / 2))
    shear = np.eye(4)
    shear[0, 2], shear[1, 2] = (p1[0] - p0[0]) / dz, (p1[1] - p0[1]) / dz
    m.apply_transform(shear)
    m.apply_translation(p0)
    return m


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
    """A thin screen on a neck and a flat stand; under 0.1 m deep, the flat screen alone (wall-mounted)."""
    if d < 0.1:  # hung on a wall, its back at -d/2: no stand, no neck (and no rng draws)
        glass_t = min(0.005, d * 0.2)
        parts = [(_box((w, d - glass_t, h), (0, -glass_t / 2, h / 2)), 0.9)]
        parts.append((_box((w * 0.94, glass_t, h * 0.9), (0, d / 2 - glass_t / 2, h / 2)), 0.25))
        return parts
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


# -- the rest of MP3D's categories ------------------------------------------------------------------


def picture(w, d, h, rng) -> list[Part]:
    """Four frame bars around a recessed canvas with a few painted shapes; the back to the wall."""
    f = float(np.clip(min(w, h) * rng.uniform(0.06, 0.1), 0.02, 0.07))
    frame = (0.3, 0.85, 1.25)[int(rng.integers(3))]
    y0, y1 = -d / 2, d / 2
    parts = [(_slab((-w / 2, y0, h - f), (w / 2, y1, h)), frame), (_slab((-w / 2, y0, 0), (w / 2, y1, f)), frame)]
    for sx in (-1, 1):
        parts.append((_slab((sx * w / 2, y0, f), (sx * (w / 2 - f), y1, h - f)), frame))
    cy = y0 + d * 0.45  # the canvas's face, well behind the frame's
    ix, z0, z1 = w / 2 - f, f, h - f  # the canvas: x in [-ix, ix], z in [z0, z1]
    iw, ih = 2 * ix, z1 - z0
    style = int(rng.integers(3))
    paint_t = min(0.0015, d * 0.05)
    canvas = 1.15 if style != 2 else 0.45
    parts.append((_slab((-ix, y0, z0), (ix, cy, z1)), canvas))

    def paint(k, lo, hi, shade):  # the k-th layer of paint, each a little in front of the last
        parts.append((_slab((lo[0], cy + k * paint_t, lo[1]), (hi[0], cy + (k + 1) * paint_t, hi[1])), shade))

    if style == 0:  # abstract: a few overlapping rectangles
        for k in range(int(rng.integers(2, 5))):
            sw, sh = iw * rng.uniform(0.2, 0.6), ih * rng.uniform(0.2, 0.6)
            x, z = rng.uniform(-ix, ix - sw), rng.uniform(z0, z1 - sh)
            paint(k, (x, z), (x + sw, z + sh), rng.uniform(0.25, 0.55) if k % 2 == 0 else rng.uniform(0.95, 1.3))
    elif style == 1:  # landscape: ground, a hill and a sun
        g = z0 + ih * rng.uniform(0.3, 0.45)
        paint(0, (-ix, z0), (ix, g), rng.uniform(0.4, 0.7))
        hx = rng.uniform(-ix, 0)
        paint(1, (hx, g), (min(ix, hx + iw * 0.55), g + ih * rng.uniform(0.1, 0.2)), rng.uniform(0.25, 0.5))
        r = min(iw, ih) * 0.12
        parts.append((_disc_y(r, r, paint_t, (rng.uniform(-ix + r, ix - r), cy + 2.5 * paint_t, z1 - ih * 0.25)), 1.3))
    else:  # portrait: a light oval head over shoulders on a dark ground
        paint(0, (-iw * 0.35, z0), (iw * 0.35, z0 + ih * 0.3), rng.uniform(0.6, 0.9))
        parts.append((_disc_y(iw * 0.2, ih * 0.24, paint_t, (0, cy + 1.5 * paint_t, z0 + ih * 0.58)), 1.25))
    return _fit(parts, w, d, h)


def cushion(w, d, h, rng) -> list[Part]:
    """A soft square pillow on its edge: a flat seamed rim round a puffed middle, maybe buttoned."""
    style = int(rng.integers(3))  # 0 knife-edge (square corners), 1 rounded, 2 rounded and buttoned
    if style == 0:
        parts = [(_slab((-w / 2, -d * 0.1, 0), (w / 2, d * 0.1, h)), 0.85)]
    else:  # a rounded square plate: two crossed boxes and four corner discs
        r, ts = min(w, h) * 0.18, d * 0.5
        parts = [(_box((w - 2 * r, ts, h), (0, 0, h / 2)), 0.9), (_box((w, ts, h - 2 * r), (0, 0, h / 2)), 0.9)]
        for sx in (-1, 1):
            for sz in (-1, 1):
                parts.append((_rod("y", r, ts, (sx * (w / 2 - r), 0, h / 2 + sz * (h / 2 - r)), 12), 0.9))
    parts.append((_blob((w * 0.94, d, h * 0.94), (0, 0, h / 2)), 1.05))
    if style == 2:  # a button in the middle of both faces
        r, t = min(w, h) * 0.05, d * 0.12
        for sy in (-1, 1):
            parts.append((_rod("y", r, t, (0, sy * (d / 2 - t / 2), h / 2), 8), 0.45))
    return _fit(parts, w, d, h)


def chest_of_drawers(w, d, h, rng) -> list[Part]:
    """A body on short feet with rows of proud drawer fronts, each with one or two knobs or pulls."""
    foot_h = rng.uniform(0.04, 0.1)
    top_t, front_t, knob_l, gap = 0.03, 0.015, 0.025, 0.012
    yb = d / 2 - knob_l - front_t  # the body's front face
    parts = []
    bun = rng.random() < 0.5
    for sx in (-1, 1):
        for sy in (-1, 1):
            c = (sx * (w / 2 - 0.06), sy * (d / 2 - 0.06) if sy < 0 else yb - 0.05, foot_h / 2)
            parts.append((_cyl(0.03, foot_h, c, 8) if bun else _box((0.05, 0.05, foot_h), c), 0.5))
    parts.append((_slab((-w / 2 + 0.01, -d / 2, foot_h), (w / 2 - 0.01, yb, h - top_t)), 0.5))
    parts.append((_slab((-w / 2, -d / 2, h - top_t), (w / 2, yb + front_t + 0.01, h)), 0.9))
    n = int(np.clip(round((h - foot_h - top_t) / 0.22) - rng.integers(0, 2), 3, 5))
    z0, z1 = foot_h + gap, h - top_t - gap
    rh = (z1 - z0) / n
    split_top = w > 0.8 and rng.random() < 0.5  # two small drawers side by side in the top row
    pulls = rng.random() < 0.4  # horizontal bar pulls instead of round knobs
    for i in range(n):
        zlo = z0 + i * rh + gap / 2
        zhi, zk = zlo + rh - gap, zlo + (rh - gap) / 2
        cols = 2 if split_top and i == n - 1 else 1
        fw = (w - 0.04 - (cols - 1) * gap) / cols
        for j in range(cols):
            xl = -w / 2 + 0.02 + j * (fw + gap)
            parts.append((_slab((xl, yb, zlo), (xl + fw, yb + front_t, zhi)), 1.0))
            nk = 2 if fw > 0.55 else 1
            for k in range(nk):
                xk = xl + fw * (k + 1) / (nk + 1)
                if pulls:
                    parts.append((_slab((xk - 0.05, yb + front_t, zk - 0.008), (xk + 0.05, d / 2, zk + 0.008)), 0.35))
                else:
                    parts.append((_rod("y", 0.015, knob_l, (xk, yb + front_t + knob_l / 2, zk), 8), 0.35))
    return _fit(parts, w, d, h)


def stool(w, d, h, rng) -> list[Part]:
    """A round or square seat on three or four thin splayed legs joined by a foot ring; no back."""
    s = min(w, d)
    seat_t = rng.uniform(0.03, 0.05)
    round_seat = rng.random() < 0.6
    n_legs = 3 if round_seat and rng.random() < 0.5 else 4
    leg_r = rng.uniform(0.012, 0.018)
    leg_shade = 0.45 if rng.random() < 0.5 else 0.75
    top = h - seat_t
    if round_seat:
        parts = [(_cyl(s / 2, seat_t, (0, 0, h - seat_t / 2), 16), 1.05)]
        r_bot = s / 2 - leg_r - 0.005  # feet on a circle inside the box
    else:
        parts = [(_box((w, d, seat_t), (0, 0, h - seat_t / 2)), 1.05)]
        r_bot = (s / 2 - leg_r - 0.005) * np.sqrt(2)  # feet in the corners
    r_top = r_bot - rng.uniform(0.0, 0.25) * s / 2  # splay
    angles = np.pi / 2 + 2 * np.pi * np.arange(n_legs) / n_legs if n_legs == 3 else np.pi / 4 + np.pi / 2 * np.arange(4)
    for a in angles:
        u = np.array([np.cos(a), np.sin(a), 0.0])
        parts.append((_strut(u * r_bot, u * r_top + (0, 0, top), leg_r, 8, square=not round_seat), leg_shade))
    zr = top * rng.uniform(0.28, 0.38)
    rr = r_bot + (r_top - r_bot) * zr / top  # the legs' distance from the axis at the ring
    if round_seat:
        ring = trimesh.creation.torus(rr, 0.009, major_sections=16, minor_sections=6)
        ring.apply_translation((0, 0, zr))
        parts.append((ring, leg_shade))
    else:  # four rails, front/back a little below the sides
        a = rr / np.sqrt(2)
        for sy in (-1, 1):
            parts.append((_box((2 * a, 0.02, 0.02), (0, sy * a, zr - 0.02)), leg_shade))
        for sx in (-1, 1):
            parts.append((_box((0.02, 2 * a, 0.02), (sx * a, 0, zr + 0.02)), leg_shade))
    return _fit(parts, w, d, h)


def towel(w, d, h, rng) -> list[Part]:
    """A wall rail on two brackets with a cloth folded over it, its front layer shorter; maybe striped."""
    rr = min(0.012, d * 0.18)  # rail radius
    t = min(0.01, d * 0.12)  # cloth thickness
    ry, rz = d / 2 - rr - t, h - rr - t  # the rail's axis
    plate = rr + t
    bx = w / 2 - plate
    parts = [(_rod("x", rr, w, (0, ry, rz), 12), 0.45)]
    for sx in (-1, 1):
        parts.append((_rod("y", rr * 0.8, ry + d / 2, (sx * bx, (ry - d / 2) / 2, rz), 8), 0.45))
        parts.append((_rod("y", plate, 0.006, (sx * bx, -d / 2 + 0.003, rz), 12), 0.45))
    tw_max = 2 * (bx - plate) - 0.02  # between the brackets
    tw = min(tw_max, w * rng.uniform(0.65, 0.85))
    tx = rng.uniform(-1, 1) * (tw_max - tw) / 2
    xl, xr = tx - tw / 2, tx + tw / 2
    parts.append((_rod("x", rr + t, tw, (tx, ry, rz), 12), 1.0))  # the fold over the rail
    style = int(rng.integers(3))
    front_lo = rz * (rng.uniform(0.35, 0.5) if style == 2 else rng.uniform(0.06, 0.18))
    parts.append((_slab((xl, ry - rr - t, 0), (xr, ry - rr, rz)), 0.85))  # the back layer, to the bottom
    yf = (ry + rr, ry + rr + t)
    if style == 1:  # a stripe across the front layer near its hem
        s0 = front_lo + (rz - front_lo) * rng.uniform(0.08, 0.15)
        s1 = s0 + (rz - front_lo) * rng.uniform(0.06, 0.12)
        shade = 0.35 if rng.random() < 0.5 else 1.3
        parts.append((_slab((xl, yf[0], front_lo), (xr, yf[1], s0)), 1.0))
        parts.append((_slab((xl, yf[0], s0), (xr, yf[1], s1)), shade))
        parts.append((_slab((xl, yf[0], s1), (xr, yf[1], rz)), 1.0))
    else:
        parts.append((_slab((xl, yf[0], front_lo), (xr, yf[1], rz)), 1.0))
    return _fit(parts, w, d, h)


def shower(w, d, h, rng) -> list[Part]:
    """A corner stall: a low tray, back and side panels, a riser with a head, a top rail on the open sides."""
    tray_h = rng.uniform(0.05, 0.1)
    pt, bar = 0.03, 0.03  # panel thickness, frame bar size
    side = 1 if rng.random() < 0.5 else -1  # the walled side
    parts = [(_slab((-w / 2, -d / 2, 0), (w / 2, d / 2, tray_h)), 1.25)]
    parts.append((_cyl(0.04, 0.004, (0, d * 0.1, tray_h + 0.002), 12), 0.3))  # drain
    parts.append((_slab((-w / 2, -d / 2, tray_h), (w / 2, -d / 2 + pt, h)), 0.9))
    xs = sorted((side * w / 2, side * (w / 2 - pt)))
    parts.append((_slab((xs[0], -d / 2 + pt, tray_h), (xs[1], d / 2, h)), 0.85))
    # the riser on the back panel: a mixer, the pipe, an arm and the head
    px = rng.uniform(-0.12, 0.12) * w
    py = -d / 2 + pt + 0.03
    zh = h - 0.15
    zm = tray_h + (zh - tray_h) * rng.uniform(0.5, 0.6)  # ~1 m up
    parts.append((_slab((px - 0.07, -d / 2 + pt, zm - 0.08), (px + 0.07, -d / 2 + pt + 0.05, zm + 0.08)), 0.5))
    parts.append((_cyl(0.012, zh + 0.04 - zm, (px, py, (zm + zh + 0.04) / 2), 8), 0.45))
    if rng.random() < 0.5:  # rain head: a flat disc at the end of an arm
        arm = min(0.3, d * 0.3)
        parts.append((_rod("y", 0.01, arm, (px, py + arm / 2, zh + 0.03), 8), 0.45))
        parts.append((_cyl(rng.uniform(0.08, 0.12), 0.025, (px, py + arm, zh + 0.0125), 16), 0.5))
    else:  # wall head: a short cylinder facing the front
        parts.append((_rod("y", 0.06, 0.1, (px, py + 0.05, zh), 16), 0.5))
    parts.append((_box((0.12, 0.1, 0.02), (side * (w / 2 - pt - 0.06), -d / 2 + pt + 0.05, h * 0.6)), 1.2))  # a shelf
    # the thin frame of the open sides: top rails and the corner post
    ox = -side * (w / 2 - bar / 2)
    parts.append((_slab((-w / 2, d / 2 - bar, h - bar), (w / 2, d / 2, h)), 0.45))
    parts.append((_box((bar, d - pt - bar, bar), (ox, (pt - bar) / 2, h - bar / 2)), 0.45))
    parts.append((_box((bar, bar, h - bar - tray_h), (ox, d / 2 - bar / 2, (h - bar + tray_h) / 2)), 0.45))
    if rng.random() < 0.5:  # a curtain, pulled to the walled side, in pleats
        cw = w * rng.uniform(0.25, 0.4)
        shade = rng.uniform(0.5, 1.3)
        n = 4
        for i in range(n):
            x0 = side * (w / 2 - pt) - side * cw * i / n
            x1 = x0 - side * cw / n
            yy = d / 2 - bar - 0.012 - (i % 2) * 0.015
            parts.append((_slab((min(x0, x1), yy - 0.01, tray_h + 0.06), (max(x0, x1), yy, h - bar)), shade))
    else:  # a glass door's frame: a middle post and sills on the tray
        parts.append((_box((bar * 0.7, bar * 0.7, h - bar - tray_h), (0, d / 2 - bar / 2, (h - bar + tray_h) / 2)), 0.45))
        parts.append((_slab((-w / 2, d / 2 - bar, tray_h), (w / 2, d / 2, tray_h + 0.02)), 0.45))
        parts.append((_box((bar, d - pt - bar, 0.02), (ox, (pt - bar) / 2, tray_h + 0.01)), 0.45))
    return _fit(parts, w, d, h)


def bathtub(w, d, h, rng) -> list[Part]:
    """A hollow tub: rim walls with a light lip round a darker raised floor, a tap on the rear rim."""
    t = rng.uniform(0.06, 0.08)
    style = int(rng.integers(3))  # 0 built in with an apron, 1 free-standing on feet, 2 a deck at the tap end
    tap_h, ov, lip_h, lt = 0.12, 0.015, 0.03, 0.01  # tap height, lip overhang, lip height, liner thickness
    rim = h - tap_h
    z0 = 0.0
    parts = []
    if style == 1:
        z0 = rng.uniform(0.06, 0.1)
        for sx in (-1, 1):
            for sy in (-1, 1):
                c = (sx * (w / 2 - 0.12), sy * (d / 2 - 0.1), z0 / 2)
                parts.append((_cyl(0.04, z0, c, 8), 0.4))
    side = 1 if rng.random() < 0.5 else -1  # the tap's end
    t_end = rng.uniform(0.15, 0.22) if style == 2 else t
    X, Y = w / 2 - ov, d / 2 - ov  # the walls' outside, under the lip
    cx = sorted((side * (X - t_end), -side * (X - t)))  # the inside: x in cx, y in [-Y + t, Y - t]
    yi = Y - t
    zw = rim - lip_h
    parts.append((_slab((-X, -Y, z0), (X, -yi, zw)), 1.0))
    parts.append((_slab((-X, yi, z0), (X, Y, zw)), 0.85 if style == 0 else 1.0))  # the apron
    parts.append((_slab((-X, -yi, z0), (cx[0], yi, zw)), 1.0))
    parts.append((_slab((cx[1], -yi, z0), (X, yi, zw)), 1.0))
    # the lip round the top, a little proud of the walls
    parts.append((_slab((-w / 2, -d / 2, zw), (w / 2, -yi, rim)), 1.25))
    parts.append((_slab((-w / 2, yi, zw), (w / 2, d / 2, rim)), 1.25))
    parts.append((_slab((-w / 2, -yi, zw), (cx[0], yi, rim)), 1.25))
    parts.append((_slab((cx[1], -yi, zw), (w / 2, yi, rim)), 1.25))
    # the inside, darker: a raised floor and a liner on the walls
    floor = z0 + rng.uniform(0.1, 0.15)
    parts.append((_slab((cx[0], -yi, z0), (cx[1], yi, floor)), 0.8))
    parts.append((_slab((cx[0], -yi, floor), (cx[1], -yi + lt, zw)), 0.85))
    parts.append((_slab((cx[0], yi - lt, floor), (cx[1], yi, zw)), 0.85))
    parts.append((_slab((cx[0], -yi + lt, floor), (cx[0] + lt, yi - lt, zw)), 0.85))
    parts.append((_slab((cx[1] - lt, -yi + lt, floor), (cx[1], yi - lt, zw)), 0.85))
    tx, ty = side * (X - t_end - 0.12), (-d / 2 - yi) / 2
    parts.append((_cyl(0.03, 0.004, (tx, 0, floor + 0.002), 12), 0.3))  # drain
    # the tap: a riser on the rear rim, a spout over the tub, two handles
    parts.append((_cyl(0.018, tap_h - 0.02, (tx, ty, rim + (tap_h - 0.02) / 2), 8), 0.4))
    parts.append((_rod("y", 0.015, 0.12, (tx, ty + 0.06, h - 0.02), 8), 0.4))
    for sx in (-1, 1):
        parts.append((_cyl(0.02, 0.05, (tx + sx * 0.08, ty, rim + 0.025), 8), 0.4))
    return _fit(parts, w, d, h)


def counter(w, d, h, rng) -> list[Part]:
    """Base cabinets on a recessed toe-kick with door and drawer fronts under an overhanging worktop."""
    island = rng.random() < 0.35  # the top overhangs the back by 0.25 m for stools
    tt = rng.uniform(0.04, 0.06)
    o, kick_h, kick_in, ft = 0.025, 0.1, 0.06, 0.018
    y_back = -d / 2 + (0.25 if island else 0.0)
    yf = d / 2 - o  # the fronts' face
    xl, xr = -w / 2 + o, w / 2 - o
    top_shade = (0.3, 0.45, 1.3)[int(rng.integers(3))]  # stone, wood or light laminate
    parts = [(_slab((xl, y_back, kick_h), (xr, yf - ft, h - tt)), 0.7)]
    parts.append((_slab((xl + 0.01, y_back, 0), (xr - 0.01, yf - kick_in, kick_h)), 0.25))
    # the fronts: columns of a drawer over a door, bar handles across
    n = max(2, int(round((xr - xl) / 0.6)))
    gap = 0.006
    cw = (xr - xl) / n
    drawers = rng.random() < 0.6
    ztop = h - tt - gap
    zd = ztop - 0.16
    for i in range(n):
        x0, x1 = xl + i * cw + gap / 2, xl + (i + 1) * cw - gap / 2
        xc = (x0 + x1) / 2
        if drawers:
            parts.append((_slab((x0, yf - ft, zd + gap / 2), (x1, yf, ztop)), 1.0))
            parts.append((_slab((xc - 0.06, yf, ztop - 0.08), (xc + 0.06, yf + 0.015, ztop - 0.065)), 0.35))
        door_top = zd - gap / 2 if drawers else ztop
        parts.append((_slab((x0, yf - ft, kick_h + gap), (x1, yf, door_top)), 1.0))
        parts.append((_slab((xc - 0.06, yf, door_top - 0.07), (xc + 0.06, yf + 0.015, door_top - 0.055)), 0.35))
    # the worktop, maybe round a sink
    if not island and w >= 1.2 and rng.random() < 0.4:
        sx = rng.uniform(-0.5, 0.5) * (w / 2 - 0.4)
        bw = 0.25
        hy0, hy1 = -d / 2 + 0.1, min(d / 2 - 0.08, -d / 2 + 0.5)
        parts.append((_slab((-w / 2, -d / 2, h - tt), (sx - bw, d / 2, h)), top_shade))
        parts.append((_slab((sx + bw, -d / 2, h - tt), (w / 2, d / 2, h)), top_shade))
        parts.append((_slab((sx - bw, hy1, h - tt), (sx + bw, d / 2, h)), top_shade))
        parts.append((_slab((sx - bw, -d / 2, h - tt), (sx + bw, hy0, h)), top_shade))
        parts.append((_slab((sx - bw, hy0, h - tt - 0.15), (sx + bw, hy1, h - 0.01)), 0.45))
    else:
        parts.append((_slab((-w / 2, -d / 2, h - tt), (w / 2, d / 2, h)), top_shade))
    return _fit(parts, w, d, h)


def fireplace(w, d, h, rng) -> list[Part]:
    """Two jambs and a lintel under a mantel shelf round a dark firebox, a hearth slab in front."""
    hearth_t = rng.uniform(0.03, 0.06)
    out = min(d * 0.45, rng.uniform(0.15, 0.25))  # how far the hearth reaches in front of the surround
    yf = d / 2 - out  # the surround's face
    chimney = h > 1.15 and rng.random() < 0.5
    mh = h * rng.uniform(0.65, 0.78) if chimney else h  # the mantel's top
    shelf_t = 0.05
    ws = w - 0.1  # the surround's width (the mantel overhangs it by 5 cm)
    jw = ws * rng.uniform(0.16, 0.24)
    surround = 1.2 if rng.random() < 0.5 else 0.7
    parts = [(_slab((-ws / 2, -d / 2 + 0.05, 0), (ws / 2, d / 2, hearth_t)), 0.6)]
    parts.append((_slab((-w / 2, -d / 2, mh - shelf_t), (w / 2, yf + min(0.05, out / 2), mh)), 0.9))
    zj = mh - shelf_t
    for sx in (-1, 1):
        xs = sorted((sx * ws / 2, sx * (ws / 2 - jw)))
        parts.append((_slab((xs[0], -d / 2, hearth_t), (xs[1], yf, zj)), surround))
    ox = ws / 2 - jw  # the opening: x in [-ox, ox], z up to op
    op = hearth_t + min(0.8, (zj - hearth_t) * rng.uniform(0.6, 0.75))
    parts.append((_slab((-ox, -d / 2, op), (ox, yf, zj)), surround))
    recess = min(0.12, (yf + d / 2) * 0.5)
    parts.append((_slab((-ox, -d / 2, hearth_t), (ox, yf - recess, op)), 0.2))
    if rng.random() < 0.5:  # logs on the grate
        lr = min(0.04, recess / 2)
        for k, dz in enumerate((lr, 2.6 * lr)):
            parts.append((_rod("x", lr, ox * (1.0 - 0.3 * k), (0, yf - recess / 2 - 0.005, hearth_t + dz), 8), 0.35))
    if chimney:  # the chimney breast up to the top
        cw = ws * rng.uniform(0.7, 0.9)
        parts.append((_slab((-cw / 2, -d / 2, mh), (cw / 2, -d / 2 + (yf + d / 2) * 0.8, h)), 1.0))
    return _fit(parts, w, d, h)


def _treadmill(w, d, h, rng) -> list[Part]:
    """A long low deck with a dark belt, two posts leaning over it, a console and handles."""
    deck_h = rng.uniform(0.15, 0.22)
    hood = min(0.3, d * 0.2)
    xd = w / 2 - 0.05
    yh = d / 2 - hood  # where the motor hood starts
    rail = min(0.1, w * 0.12)
    parts = [(_slab((-xd, -d / 2, 0), (xd, yh, deck_h)), 0.6)]
    parts.append((_slab((-xd + rail, -d / 2 + 0.02, deck_h), (xd - rail, yh, deck_h + 0.012)), 0.2))  # the belt
    for sx in (-1, 1):
        xs = sorted((sx * xd, sx * (xd - rail)))
        parts.append((_slab((xs[0], -d / 2, deck_h), (xs[1], yh, deck_h + 0.02)), 0.9))
    parts.append((_slab((-xd, yh, 0), (xd, d / 2 - 0.02, deck_h + 0.1)), 0.75))
    # two posts leaning back over the deck, a console on top, handles
    px = w / 2 - 0.05
    y0, z0 = d / 2 - hood / 2, deck_h + 0.1
    lean = min(0.2, d * 0.12)
    ztop = h - 0.14
    y1 = y0 - lean
    for sx in (-1, 1):
        parts.append((_strut((sx * px, y0, z0), (sx * px, y1, ztop), 0.03, square=True), 0.5))
    con = trimesh.creation.box(extents=(2 * px, min(0.3, d * 0.2), 0.06))
    con_t = trimesh.transformations.rotation_matrix(np.deg2rad(25), (1, 0, 0))
    con_t[:3, 3] = (0, y1 - 0.05, h - 0.1)
    con.apply_transform(con_t)
    parts.append((con, 0.7))
    screen = trimesh.creation.box(extents=(px, 0.15, 0.01))
    screen.apply_transform(con_t @ trimesh.transformations.translation_matrix((0, 0.02, 0.03)))
    parts.append((screen, 0.2))
    zb = ztop - 0.2
    yb = y0 + (y1 - y0) * (zb - z0) / (ztop - z0)
    parts.append((_rod("x", 0.016, 2 * px, (0, yb - 0.04, zb), 8), 0.4))
    zr = min(zb - 0.1, deck_h + 0.85)
    yr = y0 + (y1 - y0) * (zr - z0) / (ztop - z0)
    arm = min(0.45, d * 0.3)
    for sx in (-1, 1):
        parts.append((_rod("y", 0.016, arm, (sx * px, yr - arm / 2, zr), 8), 0.4))
    return parts


def _weight_bench(w, d, h, rng) -> list[Part]:
    """A padded bench on T-legs under a rack of two uprights holding a bar with plates."""
    yr = -d / 2 + min(rng.uniform(0.22, 0.32), d * 0.2)  # the rack's uprights
    xu = w / 2 - 0.14
    bar_z = h - rng.uniform(0.2, 0.3)
    parts = []
    for sx in (-1, 1):
        parts.append((_slab((sx * xu - 0.03, -d / 2, 0), (sx * xu + 0.03, min(d / 2, yr + 0.3), 0.05)), 0.4))
        parts.append((_box((0.05, 0.05, bar_z + 0.12), (sx * xu, yr, (bar_z + 0.12) / 2)), 0.45))
        parts.append((_slab((sx * xu - 0.025, yr + 0.025, bar_z - 0.05), (sx * xu + 0.025, yr + 0.08, bar_z - 0.01)), 0.3))
    by = yr + 0.05
    parts.append((_rod("x", 0.014, w, (0, by, bar_z), 8), 0.5))
    x = w / 2 - 0.02  # the plates, outermost smallest, outside the uprights
    rmax = min(0.22, bar_z, h - bar_z, by + d / 2, d / 2 - by)
    n = int(rng.integers(1, 4))
    for k in range(n):  # k = 0 the outermost
        pt = rng.uniform(0.025, 0.032)
        r = rmax * (1.0 - 0.2 * (n - 1 - k))
        for sx in (-1, 1):
            parts.append((_rod("x", r, pt, (sx * (x - k * 0.035 - pt / 2), by, bar_z), 16), 0.25))
    # the bench: a pad on a beam with two T-legs
    pad_z = rng.uniform(0.43, 0.48)
    bw = min(0.15, xu - 0.05)
    ya, yb = yr - 0.05, d / 2 - 0.05
    parts.append((_slab((-bw, ya, pad_z - 0.08), (bw, yb, pad_z)), 1.1))
    parts.append((_slab((-0.03, ya + 0.05, pad_z - 0.13), (0.03, yb - 0.05, pad_z - 0.08)), 0.4))
    for yl in (ya + 0.1, yb - 0.1):
        parts.append((_box((0.05, 0.05, pad_z - 0.13), (0, yl, (pad_z - 0.13) / 2)), 0.4))
        parts.append((_box((2 * bw + 0.1, 0.05, 0.04), (0, yl, 0.02)), 0.4))
    return parts


def gym_equipment(w, d, h, rng) -> list[Part]:
    """A treadmill (a long deck, two posts, a console, handles) or a weight bench under a barbell rack."""
    parts = _treadmill(w, d, h, rng) if rng.random() < 0.5 else _weight_bench(w, d, h, rng)
    return _fit(parts, w, d, h)


def seating(w, d, h, rng) -> list[Part]:
    """A long upholstered bench on legs or a tufted ottoman on short feet; low, long and backless."""
    if rng.random() < 0.5:  # bench: a thick padded top on a frame with short legs
        pad_t = rng.uniform(0.12, 0.17)
        zf, ap = h - pad_t, 0.04  # the pad's underside, the frame's apron
        parts = [(_slab((-w / 2 + 0.03, -d / 2 + 0.03, zf - ap), (w / 2 - 0.03, d / 2 - 0.03, zf)), 0.55)]
        nx = 2 if w < 1.2 else 3
        round_legs = rng.random() < 0.5
        for i in range(nx):
            x = -w / 2 + 0.06 + (w - 0.12) * i / (nx - 1)
            for sy in (-1, 1):
                c = (x, sy * (d / 2 - 0.06), (zf - ap) / 2)
                parts.append((_cyl(0.02, zf - ap, c, 8) if round_legs else _box((0.04, 0.04, zf - ap), c), 0.55))
        if zf - ap > 0.2 and rng.random() < 0.5:  # a lower shelf
            parts.append((_slab((-w / 2 + 0.05, -d / 2 + 0.05, 0.07), (w / 2 - 0.05, d / 2 - 0.05, 0.09)), 0.55))
        parts.append((_slab((-w / 2, -d / 2, zf), (w / 2, d / 2, zf + 0.015)), 0.75))  # piping
        parts.append((_slab((-w / 2, -d / 2, zf + 0.015), (w / 2, d / 2, h - 0.04)), 1.0))
        n = int(rng.integers(1, 4))  # seat cushions on top
        for i in range(n):
            parts.append((_blob((w / n, d, 0.08), (-w / 2 + (i + 0.5) * w / n, 0, h - 0.04)), 1.05))
        return _fit(parts, w, d, h)
    # ottoman: a padded block under a grid of puffs, buttons in the dips
    foot_h = rng.uniform(0.04, 0.08)
    ph = 0.08
    parts = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            parts.append((_cyl(0.025, foot_h, (sx * (w / 2 - 0.06), sy * (d / 2 - 0.06), foot_h / 2), 8), 0.3))
    parts.append((_slab((-w / 2 + 0.01, -d / 2 + 0.01, foot_h), (w / 2 - 0.01, d / 2 - 0.01, h - ph / 2 - 0.02)), 1.0))
    parts.append((_slab((-w / 2, -d / 2, h - ph / 2 - 0.04), (w / 2, d / 2, h - ph / 2)), 0.8))  # welt
    nx, ny = max(2, int(round(w / 0.32))), max(1, int(round(d / 0.28)))
    cx, cy = w / nx, d / ny
    for i in range(nx):
        for j in range(ny):
            parts.append((_blob((cx, cy, ph), (-w / 2 + (i + 0.5) * cx, -d / 2 + (j + 0.5) * cy, h - ph / 2)), 1.05))
    for i in range(1, nx):
        for j in range(1, ny):
            parts.append((_cyl(0.015, 0.01, (-w / 2 + i * cx, -d / 2 + j * cy, h - 0.025), 8), 0.4))
    return _fit(parts, w, d, h)


def clothes(w, d, h, rng) -> list[Part]:
    """Garments hanging side by side across a rail on two uprights with foot bars; some with shoulders."""
    r = 0.015
    ux = w / 2 - 0.025  # the uprights
    parts = []
    for sx in (-1, 1):
        parts.append((_slab((sx * ux - 0.025, -d / 2, 0), (sx * ux + 0.025, d / 2, 0.04)), 0.4))
        parts.append((_cyl(r, h - r - 0.04, (sx * ux, 0, (h - r + 0.04) / 2), 8), 0.45))
    parts.append((_rod("x", r, 2 * ux + 2 * r, (0, 0, h - r), 8), 0.45))
    span = 2 * (ux - r) - 0.1  # where garment centres go
    n = int(np.clip(rng.integers(4, 10), 1, max(1, int(span / 0.06) + 1)))
    xs = np.linspace(-span / 2, span / 2, n) + rng.uniform(-0.01, 0.01, n)
    zt = h - 2 * r - 0.04  # the garments' tops (the hanger's hook above)
    for x in xs:
        gt = rng.uniform(0.02, 0.05)
        gw_hi = max(0.05, min(0.5, d - 0.02))
        gw = rng.uniform(min(0.35, gw_hi), gw_hi)
        length = min(rng.uniform(0.6, 1.1), zt - 0.1)
        shade = rng.uniform(0.3, 1.3)
        kind = rng.random()
        parts.append((_cyl(0.004, h - r - zt, (x, 0, (h - r + zt) / 2), 6), 0.3))

        def slab(y0, y1, z0, z1, s):
            parts.append((_slab((x - gt / 2, y0, z0), (x + gt / 2, y1, z1)), s))

        if kind < 0.45:  # a shirt or a coat: broad shoulders over a narrower body
            sw = min(d, gw + 0.08)
            yoke = rng.uniform(0.12, 0.18)
            slab(-sw / 2, sw / 2, zt - yoke, zt, shade * 0.92)
            slab(-gw * 0.42, gw * 0.42, zt - length, zt - yoke, shade)
        elif kind < 0.75:  # a dress: a narrow top over a wider skirt
            b = length * rng.uniform(0.3, 0.4)
            slab(-gw * 0.33, gw * 0.33, zt - b, zt, shade)
            slab(-gw / 2, gw / 2, zt - length, zt - b, shade * 0.95)
        else:  # trousers: two legs
            lw = gw * 0.3
            for sy in (-1, 1):
                slab(sy * 0.008, sy * (0.008 + lw), zt - length, zt, shade)
    return _fit(parts, w, d, h)


BUILDERS = {
    "chair": chair, "couch": couch, "bed": bed, "toilet": toilet, "tv": tv,
    "potted plant": potted_plant, "sink": sink, "table": table, "cabinet": cabinet, "shelf": shelf,
    "picture": picture, "cushion": cushion, "chest of drawers": chest_of_drawers, "stool": stool, "towel": towel,
    "shower": shower, "bathtub": bathtub, "counter": counter, "fireplace": fireplace,
    "gym equipment": gym_equipment, "seating": seating, "clothes": clothes,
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
