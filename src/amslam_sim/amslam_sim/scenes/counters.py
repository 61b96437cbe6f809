"""Counter runs: a CounterTop over modules (cabinets, drawer stacks, a sink, a stove, plain base)
and the appliances standing on it. Used for kitchens and bathroom vanities.

Modules are lateral segments of the run in cells; each module of kind 'cab' or 'sink' holds a
Cabinet below the top, 'drw' a stack of Drawers in front of the solid base, 'stove' four
StoveBurners with their StoveKnobs, 'plain' nothing.
"""

from __future__ import annotations

import numpy as np

from amslam_sim.scenes.furnish import Furnisher, Placed
from amslam_sim.scenes.layout import WALLS
from amslam_sim.world.geometry import GRID_M, FurnitureFrame
from amslam_sim.world.scene import SceneObject
from amslam_sim.world.shapes import GAP

Module = tuple[str, int, int]  # (kind, first cell, cells)
SOLID_BASE = ('drw', 'stove', 'plain')


def plan_modules(rng: np.random.Generator, length: int, required: list[str],
                 fill: list[str]) -> list[Module]:
    """Split a run of ``length`` cells into 2-cell modules (a 1-cell 'plain' if odd)."""
    kinds = list(required)
    while 2 * len(kinds) + 2 <= length:
        kinds.append(fill[int(rng.integers(len(fill)))])
    kinds = [kinds[k] for k in rng.permutation(len(kinds))]
    widths = [2] * len(kinds)
    if sum(widths) < length:
        kinds.append('plain')
        widths.append(length - sum(widths))
    out, a = [], 0
    for k, w in zip(kinds, widths, strict=True):
        out.append((k, a, w))
        a += w
    return out


def counter_run(fur: Furnisher, length: int, depth: int, height: float, modules: list[Module],
                walls: tuple[str, ...] = WALLS, required: bool = True,
                ) -> tuple[Placed, list[Module]] | None:
    """Place a CounterTop with its modules against a wall."""
    base = tuple((a * GRID_M, (a + w) * GRID_M) for k, a, w in modules if k in SOLID_BASE)
    placed = fur.wall_unit('CounterTop', length, depth, height, rows=2, walls=walls,
                           required=required, base=base)
    if placed is None:
        return None
    for module in modules:
        _fill_module(fur, placed, depth * GRID_M, height, module)
    return placed, modules


def _fill_module(fur: Furnisher, counter: Placed, depth_m: float, height: float,
                 module: Module) -> None:
    k, a, w = module
    a0, a1 = a * GRID_M, (a + w) * GRID_M
    if k in ('cab', 'sink'):
        _cabinet(fur, counter, a0, a1, depth_m, height)
    if k == 'sink':
        sink(fur, counter, a0, a1, depth_m, height)
    elif k == 'drw':
        drawer_stack(fur, counter.frame, a0, a1, 0.1, height - 0.05, 3)
    elif k == 'stove':
        stove(fur, counter, a0, a1, height)


def _sub(frame: FurnitureFrame, a0: float, a1: float, d0: float,
         d1: float) -> tuple[float, float, float, float]:
    b = frame.box(a0, a1, d0, d1, 0, 0)
    return b.lo[0], b.lo[1], b.hi[0], b.hi[1]


def _cabinet(fur: Furnisher, counter: Placed, a0: float, a1: float, depth_m: float,
             height: float) -> SceneObject:
    fp = _sub(counter.frame, a0 + GAP, a1 - GAP, 0.0, depth_m - 0.02)
    return fur.b.add('Cabinet', fp, 0.0, height - 0.04 - GAP, counter.facing_deg)


def drawer_stack(fur: Furnisher, frame: FurnitureFrame, a0: float, a1: float, z_lo: float,
                 z_hi: float, n: int, depth_m: float = 0.45) -> list[SceneObject]:
    """``n`` Drawers stacked between z_lo and z_hi in front of a solid body (frame = the body's)."""
    step = (z_hi - z_lo) / n
    fp = _sub(frame, a0 + 0.01, a1 - 0.01, 0.0, depth_m)
    return [fur.b.add('Drawer', fp, z_lo + k * step + 0.005, step - 0.01, frame.facing_deg,
                      blocks_floor=True) for k in range(n)]


def sink(fur: Furnisher, counter: Placed, a0: float, a1: float, depth_m: float,
         height: float) -> SceneObject:
    """SinkBasin on the top with a Faucet behind it that runs into it."""
    f, parent = counter.frame, counter.obj.object_id
    back = 0.2 if depth_m > 0.6 else 0.16
    basin_fp = _sub(f, a0 + 0.05, a1 - 0.05, 0.08, depth_m - back)
    basin = fur.b.add('SinkBasin', basin_fp, height + 0.001, 0.15, counter.facing_deg,
                      parent=parent)
    mid = (a0 + a1) / 2
    tap_fp = _sub(f, mid - 0.03, mid + 0.03, depth_m - back - 0.12, depth_m - 0.04)
    fur.b.add('Faucet', tap_fp, height + 0.001, 0.26, counter.facing_deg, parent=parent,
              controls=basin.object_id)
    return basin


def stove(fur: Furnisher, counter: Placed, a0: float, a1: float, height: float) -> None:
    """Four burners on the top and their knobs on the front edge."""
    f, parent = counter.frame, counter.obj.object_id
    spots = [(a0 + 0.03, 0.08), (a0 + 0.27, 0.08), (a0 + 0.03, 0.4), (a0 + 0.27, 0.4)]
    for k, (a, d) in enumerate(spots):
        burner = fur.b.add('StoveBurner', _sub(f, a, a + 0.2, d, d + 0.2), height + 0.001, 0.02,
                           counter.facing_deg, parent=parent)
        ka = a0 + 0.06 + 0.11 * k
        fur.b.add('StoveKnob', _sub(f, ka, ka + 0.04, -0.03, -GAP), height - 0.035, 0.03,
                  counter.facing_deg, parent=parent, controls=burner.object_id)


APPLIANCE_SIZES = {'Microwave': (0.45, 0.36, 0.3), 'CoffeeMachine': (0.24, 0.3, 0.36),
                   'Toaster': (0.28, 0.18, 0.2)}


def appliances(fur: Furnisher, runs: list[tuple[Placed, list[Module]]], depth_m: float,
               height: float, types: list[str]) -> list[SceneObject]:
    """Stand each appliance at the back of a free module (not sink or stove), one per module."""
    slots = [(run, m) for run, mods in runs for m in mods
             if m[0] in ('cab', 'drw', 'plain') and m[2] >= 2]
    order = fur.rng.permutation(len(slots))
    out = []
    for object_type, k in zip(types, order, strict=False):
        counter, (_kind, a, w) = slots[k]
        sw, sd, sh = APPLIANCE_SIZES[object_type]
        a0 = a * GRID_M + float(fur.rng.uniform(0.01, max(0.011, w * GRID_M - sw - 0.01)))
        fp = _sub(counter.frame, a0, a0 + sw, depth_m - 0.03 - sd, depth_m - 0.03)
        out.append(fur.b.add(object_type, fp, height + 0.001, sh, counter.facing_deg,
                             parent=counter.obj.object_id))
    return out
