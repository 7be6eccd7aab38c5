"""Pictures of the study's animals, drawn by the project as flat meshes (no image files, no licence
to track): each is a few ellipses and triangles in the animal's own colours on a light disc, so a
supervisor (and later a child) sees an eagle with spread wings and a beak, a frog with eyes on top, a
mouse with round ears and a tail, rather than an abstract emblem.

:func:`animal_picture` returns the parts (mesh, colour), each centred on the item; the board draws
them above the item's disc and greys every part when the animal dies. Animals of custom food webs
get no picture (their coloured disc and name).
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


def _eagle(r: float) -> list[Part]:
    e = ellipse
    brown, white, yellow = (120, 70, 30), (250, 250, 245), (245, 190, 20)
    wings = [
        polygon(
            [(-0.05 * r, 0.1 * r), (-0.9 * r, 0.35 * r), (-0.8 * r, 0.0), (-0.1 * r, -0.15 * r)]
        ),
        polygon([(0.05 * r, 0.1 * r), (0.1 * r, -0.15 * r), (0.8 * r, 0.0), (0.9 * r, 0.35 * r)]),
    ]
    return [
        (
            _join(
                [
                    *wings,
                    e(0.2 * r, 0.42 * r, 0.0, (0.0, -0.1 * r)),
                    polygon([(-0.18 * r, -0.45 * r), (0.18 * r, -0.45 * r), (0.0, -0.75 * r)]),
                ]
            ),
            brown,
        ),
        (e(0.17 * r, 0.17 * r, 0.0, (0.0, 0.42 * r)), white),
        (polygon([(-0.05 * r, 0.5 * r), (0.05 * r, 0.5 * r), (0.0, 0.72 * r)]), yellow),
    ]


def _wolf(r: float) -> list[Part]:
    grey, light, dark = (105, 110, 125), (200, 200, 205), (30, 30, 35)
    head = _join(
        [
            ellipse(0.48 * r, 0.42 * r, 0.0, (0.0, 0.05 * r)),
            polygon([(-0.45 * r, 0.2 * r), (-0.15 * r, 0.4 * r), (-0.38 * r, 0.8 * r)]),
            polygon([(0.45 * r, 0.2 * r), (0.38 * r, 0.8 * r), (0.15 * r, 0.4 * r)]),
        ]
    )
    return [
        (head, grey),
        (ellipse(0.22 * r, 0.25 * r, 0.0, (0.0, -0.25 * r)), light),
        (
            _join(
                [
                    ellipse(0.07 * r, 0.07 * r, 0.0, (-0.18 * r, 0.15 * r)),
                    ellipse(0.07 * r, 0.07 * r, 0.0, (0.18 * r, 0.15 * r)),
                    ellipse(0.09 * r, 0.07 * r, 0.0, (0.0, -0.38 * r)),
                ]
            ),
            dark,
        ),
    ]


def _mouse(r: float) -> list[Part]:
    grey, pink, dark = (150, 140, 140), (240, 170, 180), (30, 30, 35)
    return [
        (
            _join(
                [
                    ellipse(0.42 * r, 0.32 * r, 0.0, (0.0, -0.1 * r)),
                    ellipse(0.08 * r, 0.5 * r, 1.2, (0.55 * r, -0.45 * r)),
                ]
            ),
            grey,
        ),
        (
            _join(
                [
                    ellipse(0.24 * r, 0.24 * r, 0.0, (-0.35 * r, 0.35 * r)),
                    ellipse(0.24 * r, 0.24 * r, 0.0, (0.35 * r, 0.35 * r)),
                ]
            ),
            pink,
        ),
        (
            _join(
                [
                    ellipse(0.06 * r, 0.06 * r, 0.0, (-0.15 * r, 0.0)),
                    ellipse(0.06 * r, 0.06 * r, 0.0, (0.15 * r, 0.0)),
                    ellipse(0.07 * r, 0.06 * r, 0.0, (0.0, -0.2 * r)),
                ]
            ),
            dark,
        ),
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
        (_join([*body, ellipse(0.22 * r, 0.17 * r, 0.0, (0.0, 0.6 * r))]), green),
        (polygon([(-0.03 * r, 0.76 * r), (0.03 * r, 0.76 * r), (0.0, 0.92 * r)]), red),
        (
            _join(
                [
                    ellipse(0.05 * r, 0.05 * r, 0.0, (-0.09 * r, 0.64 * r)),
                    ellipse(0.05 * r, 0.05 * r, 0.0, (0.09 * r, 0.64 * r)),
                ]
            ),
            dark,
        ),
    ]


def _bird(r: float) -> list[Part]:
    blue, dark_blue, orange, dark = (60, 120, 220), (30, 60, 150), (245, 150, 20), (20, 20, 30)
    return [
        (
            _join(
                [
                    ellipse(0.45 * r, 0.32 * r, 0.0, (-0.05 * r, -0.05 * r)),
                    ellipse(0.22 * r, 0.22 * r, 0.0, (0.35 * r, 0.25 * r)),
                    polygon([(-0.45 * r, 0.0), (-0.85 * r, 0.2 * r), (-0.8 * r, -0.2 * r)]),
                ]
            ),
            blue,
        ),
        (ellipse(0.28 * r, 0.14 * r, 0.4, (-0.1 * r, 0.0)), dark_blue),
        (polygon([(0.52 * r, 0.3 * r), (0.52 * r, 0.18 * r), (0.78 * r, 0.24 * r)]), orange),
        (ellipse(0.05 * r, 0.05 * r, 0.0, (0.4 * r, 0.3 * r)), dark),
    ]


def _frog(r: float) -> list[Part]:
    green, light, dark, white = (90, 170, 40), (170, 220, 100), (20, 40, 10), (250, 250, 245)
    return [
        (
            _join(
                [
                    ellipse(0.5 * r, 0.38 * r, 0.0, (0.0, -0.1 * r)),
                    ellipse(0.2 * r, 0.2 * r, 0.0, (-0.3 * r, 0.3 * r)),
                    ellipse(0.2 * r, 0.2 * r, 0.0, (0.3 * r, 0.3 * r)),
                    ellipse(0.3 * r, 0.1 * r, 0.5, (-0.5 * r, -0.45 * r)),
                    ellipse(0.3 * r, 0.1 * r, -0.5, (0.5 * r, -0.45 * r)),
                ]
            ),
            green,
        ),
        (ellipse(0.3 * r, 0.2 * r, 0.0, (0.0, -0.2 * r)), light),
        (
            _join(
                [
                    ellipse(0.11 * r, 0.11 * r, 0.0, (-0.3 * r, 0.32 * r)),
                    ellipse(0.11 * r, 0.11 * r, 0.0, (0.3 * r, 0.32 * r)),
                ]
            ),
            white,
        ),
        (
            _join(
                [
                    ellipse(0.05 * r, 0.05 * r, 0.0, (-0.3 * r, 0.32 * r)),
                    ellipse(0.05 * r, 0.05 * r, 0.0, (0.3 * r, 0.32 * r)),
                    ellipse(0.25 * r, 0.03 * r, 0.0, (0.0, 0.05 * r)),
                ]
            ),
            dark,
        ),
    ]


def _dragonfly(r: float) -> list[Part]:
    teal, wing, dark = (20, 150, 160), (170, 225, 235), (10, 60, 70)
    wings = [
        ellipse(0.45 * r, 0.12 * r, a, (sx * 0.35 * r, y * r))
        for sx, a, y in ((-1, -0.2, 0.3), (1, 0.2, 0.3), (-1, 0.2, 0.05), (1, -0.2, 0.05))
    ]
    return [
        (_join(wings), wing),
        (
            _join(
                [
                    ellipse(0.07 * r, 0.6 * r, 0.0, (0.0, -0.1 * r)),
                    ellipse(0.13 * r, 0.12 * r, 0.0, (0.0, 0.52 * r)),
                ]
            ),
            teal,
        ),
        (
            _join(
                [
                    ellipse(0.05 * r, 0.05 * r, 0.0, (-0.07 * r, 0.56 * r)),
                    ellipse(0.05 * r, 0.05 * r, 0.0, (0.07 * r, 0.56 * r)),
                ]
            ),
            dark,
        ),
    ]


def _fly(r: float) -> list[Part]:
    black, wing, red = (40, 40, 45), (200, 215, 230), (200, 30, 30)
    return [
        (
            _join(
                [
                    ellipse(0.32 * r, 0.18 * r, 0.6, (-0.28 * r, 0.25 * r)),
                    ellipse(0.32 * r, 0.18 * r, -0.6, (0.28 * r, 0.25 * r)),
                ]
            ),
            wing,
        ),
        (
            _join(
                [
                    ellipse(0.2 * r, 0.35 * r, 0.0, (0.0, -0.1 * r)),
                    ellipse(0.16 * r, 0.14 * r, 0.0, (0.0, 0.3 * r)),
                ]
            ),
            black,
        ),
        (
            _join(
                [
                    ellipse(0.07 * r, 0.07 * r, 0.0, (-0.1 * r, 0.36 * r)),
                    ellipse(0.07 * r, 0.07 * r, 0.0, (0.1 * r, 0.36 * r)),
                ]
            ),
            red,
        ),
    ]


def _butterfly(r: float) -> list[Part]:
    purple, orange, dark = (170, 80, 200), (250, 160, 40), (40, 20, 40)
    return [
        (
            _join(
                [
                    ellipse(0.34 * r, 0.38 * r, 0.3, (-0.36 * r, 0.22 * r)),
                    ellipse(0.34 * r, 0.38 * r, -0.3, (0.36 * r, 0.22 * r)),
                ]
            ),
            purple,
        ),
        (
            _join(
                [
                    ellipse(0.24 * r, 0.26 * r, -0.3, (-0.3 * r, -0.36 * r)),
                    ellipse(0.24 * r, 0.26 * r, 0.3, (0.3 * r, -0.36 * r)),
                    ellipse(0.1 * r, 0.1 * r, 0.0, (-0.4 * r, 0.3 * r)),
                    ellipse(0.1 * r, 0.1 * r, 0.0, (0.4 * r, 0.3 * r)),
                ]
            ),
            orange,
        ),
        (ellipse(0.06 * r, 0.55 * r, 0.0, (0.0, 0.0)), dark),
    ]


def _grasshopper(r: float) -> list[Part]:
    green, dark_green, dark = (150, 190, 40), (90, 130, 20), (20, 30, 10)
    return [
        (
            _join(
                [
                    ellipse(0.55 * r, 0.14 * r, 0.5, (-0.2 * r, 0.05 * r)),
                    ellipse(0.55 * r, 0.14 * r, -0.5, (0.2 * r, 0.05 * r)),
                ]
            ),
            dark_green,
        ),
        (
            _join(
                [
                    ellipse(0.16 * r, 0.6 * r, 0.0, (0.0, -0.1 * r)),
                    ellipse(0.16 * r, 0.15 * r, 0.0, (0.0, 0.55 * r)),
                ]
            ),
            green,
        ),
        (
            _join(
                [
                    ellipse(0.04 * r, 0.3 * r, 0.4, (-0.12 * r, 0.8 * r)),
                    ellipse(0.04 * r, 0.3 * r, -0.4, (0.12 * r, 0.8 * r)),
                ]
            ),
            dark,
        ),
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
