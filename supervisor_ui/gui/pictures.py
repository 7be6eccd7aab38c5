"""Pictures of the study's animals and plants, drawn by the project as flat meshes (no image files,
no licence to track): each is a few ellipses and triangles in the animal's own colours on a light
disc, so a supervisor and a child see an eagle with spread wings and a beak, a frog with eyes on top,
a mouse with round ears and a tail, rather than an abstract emblem.

:func:`item_picture` is how an item looks, the one definition both screens draw: the tablet's board
(:mod:`supervisor_ui.gui.board`) as meshes, the child's screen (:mod:`supervisor_ui.child_screen`)
as SVG made from the same meshes. An animal is its coloured outline, a light disc and
:func:`animal_picture` on it; a plant is :func:`plant_picture`. Each part is (mesh, colour), centred
on the item; the board greys every part when the item dies. Animals of custom food webs get no
picture (a coloured disc and their name).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import trimesh

RGB = tuple[int, int, int]
Part = tuple[trimesh.Trimesh, RGB]

#: The light disc the picture is drawn on.
BACKGROUND: RGB = (236, 228, 205)
_H = 0.0012  # thickness of a part


def ellipse(rx: float, ry: float, angle: float, at: tuple[float, float]) -> trimesh.Trimesh:
    m = trimesh.creation.cylinder(radius=1.0, height=_H, sections=20)
    m.apply_scale((rx, ry, 1.0))
    m.apply_transform(trimesh.transformations.rotation_matrix(angle, (0, 0, 1)))
    m.apply_translation((at[0], at[1], 0.0))
    return m


def polygon(points: Sequence[tuple[float, float]]) -> trimesh.Trimesh:
    """A flat convex polygon (a fan of triangles), seen from both sides."""
    v = np.array([(x, y, _H / 2 + 1e-5) for x, y in points], dtype=float)  # on top of an ellipse
    faces = [[0, k, k + 1] for k in range(1, len(points) - 1)]
    faces += [[0, k + 1, k] for k in range(1, len(points) - 1)]
    return trimesh.Trimesh(vertices=v, faces=np.array(faces), process=False)


def _join(meshes: Sequence[trimesh.Trimesh]) -> trimesh.Trimesh:
    out = trimesh.util.concatenate(list(meshes))
    assert isinstance(out, trimesh.Trimesh)
    return out


# The animals are written in units of the disc's radius ``r``: an oval is (rx, ry, x, y, angle), a
# mirrored pair is one oval on the left and its mirror image on the right.
def _oval(
    r: float, rx: float, ry: float, x: float = 0.0, y: float = 0.0, angle: float = 0.0
) -> trimesh.Trimesh:
    return ellipse(rx * r, ry * r, angle, (x * r, y * r))


def _pair(
    r: float, rx: float, ry: float, x: float, y: float, angle: float = 0.0
) -> list[trimesh.Trimesh]:
    """The oval at (-x, y), turned by ``angle``, and its mirror image at (x, y)."""
    return [_oval(r, rx, ry, -x, y, angle), _oval(r, rx, ry, x, y, -angle)]


def _poly(r: float, *points: tuple[float, float]) -> trimesh.Trimesh:
    return polygon([(x * r, y * r) for x, y in points])


def _part(colour: RGB, *meshes: trimesh.Trimesh | list[trimesh.Trimesh]) -> Part:
    """One colour's meshes (single ones and pairs), as one part."""
    flat = [m for item in meshes for m in (item if isinstance(item, list) else [item])]
    return (flat[0] if len(flat) == 1 else _join(flat), colour)


def _eagle(r: float) -> list[Part]:
    brown, white, yellow = (120, 70, 30), (250, 250, 245), (245, 190, 20)
    return [
        _part(
            brown,
            _poly(r, (-0.05, 0.1), (-0.9, 0.35), (-0.8, 0.0), (-0.1, -0.15)),
            _poly(r, (0.05, 0.1), (0.1, -0.15), (0.8, 0.0), (0.9, 0.35)),
            _oval(r, 0.2, 0.42, 0.0, -0.1),
            _poly(r, (-0.18, -0.45), (0.18, -0.45), (0.0, -0.75)),
        ),
        _part(white, _oval(r, 0.17, 0.17, 0.0, 0.42)),
        _part(yellow, _poly(r, (-0.05, 0.5), (0.05, 0.5), (0.0, 0.72))),
    ]


def _wolf(r: float) -> list[Part]:
    grey, light, dark = (105, 110, 125), (200, 200, 205), (30, 30, 35)
    return [
        _part(
            grey,
            _oval(r, 0.48, 0.42, 0.0, 0.05),
            _poly(r, (-0.45, 0.2), (-0.15, 0.4), (-0.38, 0.8)),
            _poly(r, (0.45, 0.2), (0.38, 0.8), (0.15, 0.4)),
        ),
        _part(light, _oval(r, 0.22, 0.25, 0.0, -0.25)),
        _part(dark, _pair(r, 0.07, 0.07, 0.18, 0.15), _oval(r, 0.09, 0.07, 0.0, -0.38)),
    ]


def _mouse(r: float) -> list[Part]:
    grey, pink, dark = (150, 140, 140), (240, 170, 180), (30, 30, 35)
    return [
        _part(grey, _oval(r, 0.42, 0.32, 0.0, -0.1), _oval(r, 0.08, 0.5, 0.55, -0.45, 1.2)),
        _part(pink, _pair(r, 0.24, 0.24, 0.35, 0.35)),
        _part(dark, _pair(r, 0.06, 0.06, 0.15, 0.0), _oval(r, 0.07, 0.06, 0.0, -0.2)),
    ]


def _snake(r: float) -> list[Part]:
    green, red, dark = (50, 150, 60), (220, 40, 40), (20, 30, 20)
    body = [
        ellipse(
            0.14 * r,
            0.14 * r,
            0.0,
            (0.4 * r * math.sin(2 * math.pi * k / 11), 0.5 * r - 0.1 * r * k),
        )
        for k in range(12)
    ]
    return [
        _part(green, body, _oval(r, 0.22, 0.17, 0.0, 0.6)),
        _part(red, _poly(r, (-0.03, 0.76), (0.03, 0.76), (0.0, 0.92))),
        _part(dark, _pair(r, 0.05, 0.05, 0.09, 0.64)),
    ]


def _bird(r: float) -> list[Part]:
    blue, dark_blue, orange, dark = (60, 120, 220), (30, 60, 150), (245, 150, 20), (20, 20, 30)
    return [
        _part(
            blue,
            _oval(r, 0.45, 0.32, -0.05, -0.05),
            _oval(r, 0.22, 0.22, 0.35, 0.25),
            _poly(r, (-0.45, 0.0), (-0.85, 0.2), (-0.8, -0.2)),
        ),
        _part(dark_blue, _oval(r, 0.28, 0.14, -0.1, 0.0, 0.4)),
        _part(orange, _poly(r, (0.52, 0.3), (0.52, 0.18), (0.78, 0.24))),
        _part(dark, _oval(r, 0.05, 0.05, 0.4, 0.3)),
    ]


def _frog(r: float) -> list[Part]:
    green, light, dark, white = (90, 170, 40), (170, 220, 100), (20, 40, 10), (250, 250, 245)
    return [
        _part(
            green,
            _oval(r, 0.5, 0.38, 0.0, -0.1),
            _pair(r, 0.2, 0.2, 0.3, 0.3),
            _pair(r, 0.3, 0.1, 0.5, -0.45, 0.5),
        ),
        _part(light, _oval(r, 0.3, 0.2, 0.0, -0.2)),
        _part(white, _pair(r, 0.11, 0.11, 0.3, 0.32)),
        _part(dark, _pair(r, 0.05, 0.05, 0.3, 0.32), _oval(r, 0.25, 0.03, 0.0, 0.05)),
    ]


def _dragonfly(r: float) -> list[Part]:
    teal, wing, dark = (20, 150, 160), (170, 225, 235), (10, 60, 70)
    wings = [
        ellipse(0.45 * r, 0.12 * r, a, (sx * 0.35 * r, y * r))
        for sx, a, y in ((-1, -0.2, 0.3), (1, 0.2, 0.3), (-1, 0.2, 0.05), (1, -0.2, 0.05))
    ]
    return [
        _part(wing, wings),
        _part(teal, _oval(r, 0.07, 0.6, 0.0, -0.1), _oval(r, 0.13, 0.12, 0.0, 0.52)),
        _part(dark, _pair(r, 0.05, 0.05, 0.07, 0.56)),
    ]


def _fly(r: float) -> list[Part]:
    black, wing, red = (40, 40, 45), (200, 215, 230), (200, 30, 30)
    return [
        _part(wing, _pair(r, 0.32, 0.18, 0.28, 0.25, 0.6)),
        _part(black, _oval(r, 0.2, 0.35, 0.0, -0.1), _oval(r, 0.16, 0.14, 0.0, 0.3)),
        _part(red, _pair(r, 0.07, 0.07, 0.1, 0.36)),
    ]


def _butterfly(r: float) -> list[Part]:
    purple, orange, dark = (170, 80, 200), (250, 160, 40), (40, 20, 40)
    return [
        _part(purple, _pair(r, 0.34, 0.38, 0.36, 0.22, 0.3)),
        _part(orange, _pair(r, 0.24, 0.26, 0.3, -0.36, -0.3), _pair(r, 0.1, 0.1, 0.4, 0.3)),
        _part(dark, _oval(r, 0.06, 0.55)),
    ]


def _grasshopper(r: float) -> list[Part]:
    green, dark_green, dark = (150, 190, 40), (90, 130, 20), (20, 30, 10)
    return [
        _part(dark_green, _pair(r, 0.55, 0.14, 0.2, 0.05, 0.5)),
        _part(green, _oval(r, 0.16, 0.6, 0.0, -0.1), _oval(r, 0.16, 0.15, 0.0, 0.55)),
        _part(dark, _pair(r, 0.04, 0.3, 0.12, 0.8, 0.4)),
    ]


_PICTURES: dict[str, Callable[[float], list[Part]]] = {
    "eagle": _eagle,
    "wolf": _wolf,
    "mouse": _mouse,
    "snake": _snake,
    "bird": _bird,
    "frog": _frog,
    "dragonfly": _dragonfly,
    "fly": _fly,
    "butterfly": _butterfly,
    "grasshopper": _grasshopper,
}


def animal_picture(name: str, r: float) -> list[Part] | None:
    """The parts of ``name``'s picture inside a disc of radius ``r`` (None: no picture for it)."""
    draw = _PICTURES.get(name)
    return None if draw is None else draw(r)


# ------------------------------------------------------------------------------ the plants
def _disc(radius: float, height: float = 0.002) -> trimesh.Trimesh:
    return trimesh.creation.cylinder(radius=radius, height=height, sections=24)


def _concat(meshes: Sequence[trimesh.Trimesh]) -> trimesh.Trimesh:
    return _join(meshes)


def plant_picture(species: str, r: float) -> list[Part]:
    """A simple recognisable shape per plant species: petals, an apple with a leaf, ears of wheat."""
    colour = PLANT_COLOURS.get(species, (120, 180, 90))
    if species == "flower":
        petals = [ellipse(r * 0.42, r * 0.42, 0, (r * 0.55 * math.cos(a), r * 0.55 * math.sin(a)))
                  for a in np.linspace(0, 2 * math.pi, 6)[:-1]]  # fmt: skip
        return [
            (_concat(petals), colour),
            (_disc(r * 0.35, 0.003), (250, 210, 40)),
        ]
    if species == "apple":
        return [
            (_disc(r * 0.9), colour),
            (ellipse(r * 0.45, r * 0.2, 0.6, (r * 0.35, r * 0.95)), (60, 150, 40)),
        ]
    if species == "wheat":
        ears = [
            ellipse(r * 0.22, r * 0.75, a, (r * 0.6 * math.sin(-a), 0.0))
            for a in (-0.45, 0.0, 0.45)
        ]
        return [(_concat(ears), colour)]
    return [(_disc(r * 0.9), colour)]


# ------------------------------------------------------------------------------ an item
ANIMAL_COLOURS: dict[str, RGB] = {
    "eagle": (150, 95, 45),
    "wolf": (110, 115, 130),
    "mouse": (205, 160, 150),
    "snake": (60, 150, 70),
    "bird": (65, 125, 225),
    "frog": (135, 200, 55),
    "dragonfly": (30, 175, 185),
    "fly": (60, 60, 70),
    "butterfly": (185, 95, 215),
    "grasshopper": (185, 190, 35),
}
PLANT_COLOURS: dict[str, RGB] = {
    "flower": (240, 110, 175),
    "apple": (215, 40, 40),
    "wheat": (225, 180, 60),
}
#: The share of an animal's disc its picture fills (inside its coloured outline).
PICTURE_SCALE = 0.86


def item_colour(name: str, species: str, kind: str) -> RGB:
    """An item's own colour: its outline (an animal) or its body (a plant)."""
    if kind == "animal" and name in ANIMAL_COLOURS:
        return ANIMAL_COLOURS[name]
    if species in PLANT_COLOURS:
        return PLANT_COLOURS[species]
    h = sum(ord(c) for c in name) * 47 % 360  # a stable colour for items of custom webs
    r, g, b = (int(200 * max(0.0, math.cos(math.radians(h - off)))) + 40 for off in (0, 120, 240))
    return r, g, b


def item_picture(name: str, kind: str, species: str, r: float) -> list[Part]:
    """How the item looks inside its contact disc of radius ``r``, bottom part first: an animal is
    its outline, its disc and its picture (a custom animal: a white outline round a disc of its
    colour), a plant its :func:`plant_picture`."""
    if kind != "animal":
        return plant_picture(species, r)
    colour = item_colour(name, species, kind)
    picture = animal_picture(name, r * PICTURE_SCALE)
    if picture is None:
        return [(_disc(r, 0.0015), (255, 255, 255)), (_disc(r * PICTURE_SCALE), colour)]
    return [(_disc(r, 0.0015), colour), (_disc(r * PICTURE_SCALE), BACKGROUND), *picture]
