"""Box shapes of every object type, built in the furniture-local frame of :class:`FurnitureFrame`.

A builder gets the frame (footprint + facing), the base height ``z0`` and the height ``h`` in
metres and returns a :class:`Built`: boxes drawn closed, boxes drawn open, receptacle surfaces
(closed state) and how far contents move on opening. Local coordinates: ``a`` lateral in
``[0, W]``, ``d`` depth from the front face (0) to the back (``D``), ``z`` up. Faces of different
boxes never coincide where both could be seen (small gaps), which keeps GL backends free of
z-fighting.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

from amslam_common.objects import kind
from amslam_sim.world.catalogue import door_sweep_cells
from amslam_sim.world.geometry import GRID_M, Box, FurnitureFrame, Surface, Vec3

GAP = 0.005  # metres between faces that would otherwise touch
PANEL = 0.02  # thickness of cabinet panels and doors


@dataclass
class Built:
    shape: list[Box]
    shape_open: list[Box] = field(default_factory=list)
    surfaces: list[Surface] = field(default_factory=list)
    open_shift: Vec3 = (0.0, 0.0, 0.0)


Builder = Callable[..., Built]


# ---------------------------------------------------------------------------------------------
# Small objects


# Contents of these movable receptacles stand this fraction of its height above its base.
_SINK_IN = {'Bowl': 0.4, 'Pot': 0.35, 'Cup': 0.5, 'Mug': 0.5, 'Pan': 0.4, 'Toaster': 0.6,
            'GarbageCan': 0.1}


def block(f: FurnitureFrame, z0: float, h: float, object_type: str = '', **_: object) -> Built:
    """One solid box; receptacles get a surface on top (or sunk in, for bowls, cups...)."""
    shape = [f.box(0, f.width, 0, f.depth, z0, z0 + h)]
    surfaces = []
    if object_type and kind(object_type).receptacle:
        top = z0 + h * _SINK_IN.get(object_type, 1.0)
        surfaces = [f.surface(0, f.width, 0, f.depth, top)]
    return Built(shape, surfaces=surfaces)


def box_container(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    """A cardboard Box: solid when closed; walls, bottom and a lid at the back when open."""
    w, d, t = f.width, f.depth, 0.01
    walls = _hollow(f, z0, h, t, t)
    lid = f.box(0, w, d + GAP, d + GAP + t, z0 + h - 0.02, z0 + h - 0.02 + d)
    inner = f.surface(t, w - t, t, d - t, z0 + t, h - t)
    return Built([f.box(0, w, 0, d, z0, z0 + h)], [*walls, lid], [inner])


def _hollow(f: FurnitureFrame, z0: float, h: float, wall: float, bottom: float,
            d0: float = 0.0) -> list[Box]:
    """Bottom slab and four walls of an open-topped container occupying depth [d0, D]."""
    w, d = f.width, f.depth
    return [
        f.box(wall, w - wall, d0 + wall, d - wall, z0, z0 + bottom),
        f.box(0, wall, d0, d, z0, z0 + h), f.box(w - wall, w, d0, d, z0, z0 + h),
        f.box(wall, w - wall, d0, d0 + wall, z0, z0 + h),
        f.box(wall, w - wall, d - wall, d, z0, z0 + h),
    ]


def basin(f: FurnitureFrame, z0: float, h: float, wall: float = 0.02, bottom: float = 0.02,
          **_: object) -> Built:
    """Open-topped container (SinkBasin, BathtubBasin, GarbageCan, LaundryHamper)."""
    inner = f.surface(wall, f.width - wall, wall, f.depth - wall, z0 + bottom)
    return Built(_hollow(f, z0, h, wall, bottom), surfaces=[inner])


def bathtub(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    return basin(f, z0, h, wall=0.08, bottom=0.1)


def bin_(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    return basin(f, z0, h, wall=0.015, bottom=0.03)


# ---------------------------------------------------------------------------------------------
# Tables, seats, beds


def _legs(f: FurnitureFrame, z0: float, z1: float, t: float = 0.05,
          inset: float = 0.02) -> list[Box]:
    w, d = f.width, f.depth
    spots = [(inset, inset), (w - inset - t, inset), (inset, d - inset - t),
             (w - inset - t, d - inset - t)]
    return [f.box(a, a + t, b, b + t, z0, z1) for a, b in spots]


def table(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    """Top slab on four legs (DiningTable, CoffeeTable, SideTable)."""
    top = f.box(0, f.width, 0, f.depth, z0 + h - 0.04, z0 + h)
    surface = f.surface(0.02, f.width - 0.02, 0.02, f.depth - 0.02, z0 + h)
    return Built([top, *_legs(f, z0, z0 + h - 0.04)], surfaces=[surface])


def desk(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    """Top slab on two side panels."""
    w, d = f.width, f.depth
    top = f.box(0, w, 0, d, z0 + h - 0.04, z0 + h)
    sides = [f.box(0.02, 0.06, 0.04, d - 0.02, z0, z0 + h - 0.04),
             f.box(w - 0.06, w - 0.02, 0.04, d - 0.02, z0, z0 + h - 0.04)]
    surface = f.surface(0.02, w - 0.02, 0.02, d - 0.02, z0 + h)
    return Built([top, *sides], surfaces=[surface])


def seat(f: FurnitureFrame, z0: float, h: float, seat_h: float = 0.42, back: float = 0.22,
         arm: float = 0.15, **_: object) -> Built:
    """Sofa / ArmChair: base, backrest at the back, two arms."""
    w, d = f.width, f.depth
    boxes = [f.box(0, w, 0, d - back - GAP, z0, z0 + seat_h),
             f.box(0, w, d - back, d, z0, z0 + h),
             f.box(0, arm, 0, d - back - GAP, z0 + seat_h + GAP, z0 + seat_h + 0.2),
             f.box(w - arm, w, 0, d - back - GAP, z0 + seat_h + GAP, z0 + seat_h + 0.2)]
    surface = f.surface(arm, w - arm, 0.02, d - back - 0.02, z0 + seat_h)
    return Built(boxes, surfaces=[surface])


def chair(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    w, d = f.width, f.depth
    seat_box = f.box(0, w, 0, d, z0 + 0.42, z0 + 0.46)
    back = f.box(0, w, d - 0.05, d, z0 + 0.46 + GAP, z0 + h)
    return Built([seat_box, back, *_legs(f, z0, z0 + 0.42, t=0.04, inset=0.01)])


def bed(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    """FurnitureFrame, mattress and a headboard at the back (the foot end is the front)."""
    w, d = f.width, f.depth
    boxes = [f.box(0, w, 0, d - 0.08 - GAP, z0, z0 + 0.3),
             f.box(0.03, w - 0.03, 0.03, d - 0.1, z0 + 0.3 + GAP, z0 + 0.52),
             f.box(0, w, d - 0.08, d, z0, z0 + h)]
    surface = f.surface(0.05, w - 0.05, 0.05, d - 0.12, z0 + 0.52)
    return Built(boxes, surfaces=[surface])


def cart(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    """Two shelves on four posts."""
    w, d = f.width, f.depth
    low, top = z0 + 0.25, z0 + h - 0.02
    slabs = [f.box(0, w, 0, d, low, low + 0.02), f.box(0, w, 0, d, top, z0 + h)]
    posts = [b for z_lo, z_hi in ((z0, low - GAP), (low + 0.02 + GAP, top - GAP))
             for b in _legs(f, z_lo, z_hi, t=0.03, inset=0.0)]
    surfaces = [f.surface(0.04, w - 0.04, 0.04, d - 0.04, low + 0.02, top - low - 0.03),
                f.surface(0.01, w - 0.01, 0.01, d - 0.01, z0 + h)]
    return Built([*slabs, *posts], surfaces=surfaces)


def toilet(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    w, d = f.width, f.depth
    tank_d = 0.2
    boxes = [f.box(w / 2 - 0.12, w / 2 + 0.12, 0.12, d - tank_d - GAP, z0, z0 + 0.38),
             f.box(0.02, w - 0.02, 0, d - tank_d - GAP, z0 + 0.38 + GAP, z0 + 0.45),
             f.box(0, w, d - tank_d, d, z0, z0 + h)]
    surfaces = [f.surface(0.01, w - 0.01, d - tank_d + 0.01, d - 0.01, z0 + h),
                f.surface(0.04, w - 0.04, 0.02, d - tank_d - 0.02, z0 + 0.45)]
    return Built(boxes, surfaces=surfaces)


# ---------------------------------------------------------------------------------------------
# Storage: counters, dressers, shelves, cabinets, drawers, fridges, safes, microwaves


def counter(f: FurnitureFrame, z0: float, h: float,
            base: tuple[tuple[float, float], ...] | None = None, **_: object) -> Built:
    """CounterTop: a top slab over solid base segments (lateral ranges); gaps hold cabinets."""
    w, d = f.width, f.depth
    segments = ((0.0, w),) if base is None else base
    boxes = [f.box(0, w, 0, d, z0 + h - 0.04, z0 + h)]
    boxes += [f.box(max(a0, 0.0), min(a1, w), 0.03, d, z0, z0 + h - 0.04 - GAP)
              for a0, a1 in segments if min(a1, w) > max(a0, 0.0)]
    surface = f.surface(0.02, w - 0.02, 0.02, d - 0.02, z0 + h)
    return Built(boxes, surfaces=[surface])


def dresser(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    w, d = f.width, f.depth
    boxes = [f.box(0, w, 0.03, d, z0, z0 + h - 0.04 - GAP),
             f.box(0, w, 0, d, z0 + h - 0.04, z0 + h)]
    return Built(boxes, surfaces=[f.surface(0.02, w - 0.02, 0.02, d - 0.02, z0 + h)])


def shelf(f: FurnitureFrame, z0: float, h: float, levels: int = 3, **_: object) -> Built:
    """Bookshelf: two sides, a back, and ``levels`` shelf boards (the lowest near the floor)."""
    w, d, t = f.width, f.depth, 0.03
    heights = [z0 + 0.05 + k * (h - 0.08) / levels for k in range(levels)] + [z0 + h - t]
    boxes = [f.box(0, t, 0, d, z0, z0 + h), f.box(w - t, w, 0, d, z0, z0 + h),
             f.box(t + GAP, w - t - GAP, d - 0.02, d, z0, z0 + h - t - GAP)]
    boxes += [f.box(t + GAP, w - t - GAP, 0, d - 0.02 - GAP, z, z + t) for z in heights]
    surfaces = [f.surface(t + 0.01, w - t - 0.01, 0.01, d - 0.03, z + t, nz - z - t)
                for z, nz in itertools.pairwise(heights)]
    surfaces.append(f.surface(0.01, w - 0.01, 0.01, d - 0.01, z0 + h))
    return Built(boxes, surfaces=surfaces)


def _swing_doors(f: FurnitureFrame, z0: float, z1: float, n: int, reach: float,
                 d_front: float) -> list[Box]:
    """Open swing doors (n = 1 hinged left, 2 hinged at both sides) sticking out of the front."""
    w = f.width
    out = min(w / n - 0.01, reach)
    doors = [f.box(0, PANEL, d_front - out, d_front - GAP, z0, z1)]
    if n == 2:
        doors.append(f.box(w - PANEL, w, d_front - out, d_front - GAP, z0, z1))
    return doors


def _carcass(f: FurnitureFrame, z0: float, h: float, bottom: float, d_front: float) -> list[Box]:
    """Back, sides, top and bottom panels of a box open at the front (d = d_front)."""
    w, d, t = f.width, f.depth, PANEL
    return [f.box(0, w, d - t, d, z0, z0 + h),
            f.box(0, t, d_front, d - t - GAP, z0, z0 + h),
            f.box(w - t, w, d_front, d - t - GAP, z0, z0 + h),
            f.box(t + GAP, w - t - GAP, d_front, d - t - GAP, z0 + h - t, z0 + h),
            f.box(t + GAP, w - t - GAP, d_front, d - t - GAP, z0, z0 + bottom)]


def _reach(object_type: str) -> float:
    """How far an open door may stick out: inside its sweep, or a door width when it has none."""
    cells = door_sweep_cells(object_type)
    return cells * GRID_M - 0.02 if cells else math.inf


def cabinet(f: FurnitureFrame, z0: float, h: float, doors: int | None = None,
            object_type: str = 'Cabinet', bottom: float = 0.06,
            shelves: tuple[float, ...] = (), **_: object) -> Built:
    """Openable box with swing doors: Cabinet, Fridge, Safe, Microwave.

    ``shelves`` are extra board heights above z0 (fridge shelves). Contents stand on the bottom and
    on the shelves, in the front part (visible through the opened doors).
    """
    w, d, t = f.width, f.depth, PANEL
    n = doors if doors is not None else (2 if w > 0.3 else 1)
    d_front = 0.01
    closed = [f.box(0, w, d_front, d, z0, z0 + h)]
    opened = _carcass(f, z0, h, bottom, d_front)
    opened += [f.box(t + GAP, w - t - GAP, d_front, d - t - GAP, z0 + s, z0 + s + t)
               for s in shelves]
    opened += _swing_doors(f, z0 + GAP, z0 + h - GAP, n, _reach(object_type), d_front)
    levels = [bottom, *(s + t for s in shelves), h - t]
    front = min(d - t - 0.01, d_front + 0.35)
    surfaces = [f.surface(t + 0.01, w - t - 0.01, d_front + 0.02, front, z0 + lo, hi - lo - 0.01)
                for lo, hi in zip(levels[:-1], [s for s in shelves] + [h - t], strict=True)]
    return Built(closed, opened, surfaces)


def fridge(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    return cabinet(f, z0, h, doors=2, object_type='Fridge', bottom=0.12,
                   shelves=(0.65 * h / 1.8, 1.15 * h / 1.8))


def safe(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    return cabinet(f, z0, h, doors=2, object_type='Safe', bottom=0.04)


def microwave(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    return cabinet(f, z0, h, doors=1, object_type='Microwave', bottom=0.02)


DRAWER_SLIDE_M = 0.23


def drawer(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    """A drawer: a solid block when closed; a low tray slid out by DRAWER_SLIDE_M when open.

    Contents stand on the part of the tray that comes out (``open_shift`` moves them), behind a
    low front panel so that they can be seen from above.
    """
    w, d, s = f.width, f.depth, DRAWER_SLIDE_M
    closed = [f.box(0, w, GAP, d, z0, z0 + h)]
    tray = [f.box(0, w, GAP, GAP + PANEL, z0, z0 + 0.6 * h),
            *_hollow(f, z0, 0.5 * h, 0.01, 0.015, d0=GAP + PANEL + GAP)]
    shift = f.forward(s)
    opened = [b.translated(shift) for b in tray]
    inner = f.surface(0.02, w - 0.02, GAP + PANEL + 0.04, min(d - 0.02, s - 0.01), z0 + 0.015,
                      h - 0.03)
    return Built(closed, opened, [inner], open_shift=shift)


# ---------------------------------------------------------------------------------------------
# Appliances, fixtures, decor


def burner(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    return Built([f.box(0, f.width, 0, f.depth, z0, z0 + h)],
                 surfaces=[f.surface(0, f.width, 0, f.depth, z0 + h)])


def coffee_machine(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    w, d = f.width, f.depth
    boxes = [f.box(0, w, 0, d, z0, z0 + 0.03),
             f.box(0, w, 0.55 * d, d, z0 + 0.03 + GAP, z0 + h),
             f.box(0.1 * w, 0.9 * w, 0.2 * d, 0.55 * d - GAP, z0 + h - 0.08, z0 + h)]
    surface = f.surface(0.1 * w, 0.9 * w, 0.02, 0.5 * d, z0 + 0.03, h - 0.12)
    return Built(boxes, surfaces=[surface])


def faucet(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    """Post at the back and a spout reaching forward at the top."""
    w, d = f.width, f.depth
    return Built([f.box(0, w, d - 0.05, d, z0, z0 + h - 0.04 - GAP),
                  f.box(0, w, 0, d, z0 + h - 0.04, z0 + h)])


def lamp(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    """Base, pole and shade (DeskLamp, FloorLamp)."""
    w, d = f.width, f.depth
    pole = 0.03 if h < 1.0 else 0.04
    base_h = 0.03
    shade_h = 0.3 * h if h < 1.0 else 0.35
    return Built([
        f.box(0.2 * w, 0.8 * w, 0.2 * d, 0.8 * d, z0, z0 + base_h),
        f.box(w / 2 - pole / 2, w / 2 + pole / 2, d / 2 - pole / 2, d / 2 + pole / 2,
              z0 + base_h + GAP, z0 + h - shade_h - GAP),
        f.box(0, w, 0, d, z0 + h - shade_h, z0 + h),
    ])


def television(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    w, d = f.width, f.depth
    return Built([f.box(0.35 * w, 0.65 * w, 0, d, z0, z0 + 0.06),
                  f.box(0, w, 0.02, d - 0.02, z0 + 0.06 + GAP, z0 + h)])


def house_plant(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    w, d = f.width, f.depth
    return Built([f.box(0.2 * w, 0.8 * w, 0.2 * d, 0.8 * d, z0, z0 + 0.35 * h),
                  f.box(0, w, 0, d, z0 + 0.35 * h + GAP, z0 + h)])


def wall_bar(f: FurnitureFrame, z0: float, h: float, **_: object) -> Built:
    """Towel holders and hangers: a bar away from the wall; things hang on top of it."""
    w, d = f.width, f.depth
    return Built([f.box(0, w, 0, d, z0, z0 + h)], surfaces=[f.surface(0, w, 0, d, z0 + h)])


BUILDERS: dict[str, Builder] = {
    'DiningTable': table, 'CoffeeTable': table, 'SideTable': table, 'Desk': desk,
    'Sofa': seat, 'ArmChair': seat, 'Chair': chair, 'Bed': bed, 'Cart': cart, 'Toilet': toilet,
    'CounterTop': counter, 'Dresser': dresser, 'Shelf': shelf, 'Cabinet': cabinet,
    'Fridge': fridge, 'Safe': safe, 'Microwave': microwave, 'Drawer': drawer,
    'SinkBasin': basin, 'BathtubBasin': bathtub, 'GarbageCan': bin_, 'LaundryHamper': bin_,
    'StoveBurner': burner, 'CoffeeMachine': coffee_machine, 'Faucet': faucet,
    'DeskLamp': lamp, 'FloorLamp': lamp, 'Television': television, 'HousePlant': house_plant,
    'TowelHolder': wall_bar, 'HandTowelHolder': wall_bar, 'ToiletPaperHanger': wall_bar,
    'Box': box_container,
}


def build(object_type: str, f: FurnitureFrame, z0: float, h: float, **options: object) -> Built:
    """Shape of an object type in a frame; unknown types become one solid box."""
    kind(object_type)
    builder = BUILDERS.get(object_type, block)
    return builder(f, z0, h, object_type=object_type, **options)
