"""Room recipes: which furniture, appliances, fixtures and clutter each room type gets.

Each recipe draws its choices from the layout stream only (so valid_seen shares train layouts);
a required piece that does not fit raises LayoutFailedError and the generator retries.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from amslam_sim.scenes.counters import appliances, counter_run, drawer_stack, plan_modules
from amslam_sim.scenes.furnish import Furnisher, LayoutFailedError, Placed
from amslam_sim.scenes.layout import WALLS, FloorPlan
from amslam_sim.world.geometry import GRID_M
from amslam_sim.world.scene import SceneObject

# Room size range in cells (both sides), 0.25 m each.
ROOM_CELLS: dict[str, tuple[int, int]] = {
    'kitchen': (20, 30), 'living_room': (22, 32), 'bedroom': (18, 27), 'bathroom': (12, 18),
}
ROOM_HEIGHT_M = 2.6


def chance(fur: Furnisher, p: float) -> bool:
    return bool(fur.rng.random() < p)


def between(fur: Furnisher, lo: int, hi: int) -> int:
    """Integer in [lo, hi]."""
    return int(fur.rng.integers(lo, hi + 1))


# -- shared pieces -----------------------------------------------------------------------------


def door(fur: Furnisher) -> None:
    """A 1 m door on some wall, with three rows in front of it kept free."""
    for wall, t in fur.wall_slots(4, 1):
        if t < 1 or t + 5 > fur.plan.wall_length(wall):
            continue
        fur.plan.keep(fur.plan.wall_rect(wall, t, 4, 3))
        fur.wall_fixture('Door', 4, 0.0, 2.05, 0.03, max_below=0.01, at=(wall, t))
        return
    raise LayoutFailedError('no wall for the door')


def windows(fur: Furnisher, n: int) -> None:
    for _ in range(n):
        fur.wall_fixture('Window', between(fur, 4, 6), 0.95, 1.1, 0.02, max_below=0.92)


def paintings(fur: Furnisher, n: int) -> None:
    for _ in range(n):
        fur.wall_fixture('Painting', between(fur, 2, 4), 1.35, 0.6, 0.03, max_below=1.25)


def lamp_on(fur: Furnisher, unit: Placed, object_type: str = 'DeskLamp') -> SceneObject:
    """A lamp at the back of a table-like unit's top."""
    f, h = unit.frame, unit.obj.bbox.hi[2]
    mid = f.width / 2 + float(fur.rng.uniform(-0.2, 0.2)) * max(0.0, f.width - 0.3)
    b = f.box(mid - 0.09, mid + 0.09, f.depth - 0.22, f.depth - 0.04, 0, 0)
    return fur.b.add(object_type, (b.lo[0], b.lo[1], b.hi[0], b.hi[1]), h + 0.001, 0.45,
                     unit.facing_deg, parent=unit.obj.object_id)


def side_table(fur: Furnisher, anchor: Placed | None, lamp: bool) -> Placed | None:
    st = fur.beside(anchor, 'SideTable', 2, 2, 0.6) if anchor else None
    st = st or fur.wall_unit('SideTable', 2, 2, 0.6, rows=2)
    if st is None:
        return None
    if chance(fur, 0.6):
        f = st.frame
        drawer_stack(fur, f, 0.08, f.width - 0.08, 0.38, 0.555, 1, depth_m=f.depth - 0.04)
    if lamp:
        lamp_on(fur, st)
    return st


def dresser(fur: Furnisher, width: int, height: float, rows_of_drawers: int) -> Placed | None:
    d = fur.wall_unit('Dresser', width, 2, height, rows=2)
    if d is None:
        return None
    f, cols = d.frame, max(1, width // 2)
    col_w = f.width / cols
    for c in range(cols):
        drawer_stack(fur, f, c * col_w + 0.01, (c + 1) * col_w - 0.01, 0.08, height - 0.06,
                     rows_of_drawers)
    return d


def table_with_chairs(fur: Furnisher, w: tuple[int, int], d: tuple[int, int],
                      chairs: tuple[int, int]) -> Placed | None:
    t = fur.free_unit('DiningTable', between(fur, *w), between(fur, *d), 0.75, ring=1)
    if t is not None:
        fur.chairs_around(t, between(fur, *chairs))
    return t


def maybe(fur: Furnisher, p: float, object_type: str, length: int, depth: int, height: float,
          **options: Any) -> Placed | None:
    return fur.wall_unit(object_type, length, depth, height, **options) if chance(fur, p) \
        else None


# -- recipes -----------------------------------------------------------------------------------


def kitchen(fur: Furnisher) -> None:
    door(fur)
    longest = max(fur.plan.nx, fur.plan.ny)
    length = between(fur, 10, min(16, longest - 2))
    mods = plan_modules(fur.rng, length, ['sink', 'stove', 'cab', 'drw'], ['cab', 'drw', 'plain'])
    runs = [counter_run(fur, length, 3, 0.9, mods)]
    fur.wall_unit('Fridge', 3, 3, 1.8, required=True)
    if chance(fur, 0.6):
        n2 = between(fur, 6, 10)
        runs.append(counter_run(fur, n2, 3, 0.9, plan_modules(fur.rng, n2, ['cab', 'drw'],
                                                              ['cab', 'plain']), required=False))
    extra = [t for t, p in (('CoffeeMachine', 0.8), ('Toaster', 0.6)) if chance(fur, p)]
    placed = appliances(fur, [r for r in runs if r is not None], 3 * GRID_M, 0.9,
                        ['Microwave', *extra])
    if not placed or placed[0].object_type != 'Microwave':
        raise LayoutFailedError('no counter module free for the microwave')
    if chance(fur, 0.7):
        t = table_with_chairs(fur, (4, 6), (3, 4), (2, 4))
    else:
        t = fur.free_unit('CounterTop', between(fur, 5, 7), 3, 0.9, ring=2, required=False)
        if t is not None:
            drawer_stack(fur, t.frame, 0.3, 0.8, 0.1, 0.85, 2)
    fur.wall_unit('GarbageCan', 1, 1, 0.4, required=True)
    maybe(fur, 0.4, 'Shelf', 4, 2, 1.5, rows=1, levels=3)
    maybe(fur, 0.2, 'Cart', 2, 2, 0.8)
    windows(fur, between(fur, 1, 2))
    fur.clutter(['Box', 'HousePlant', 'GarbageCan'], between(fur, 0, 2))
    del t


def living_room(fur: Furnisher) -> None:
    door(fur)
    sofa = fur.wall_unit('Sofa', between(fur, 7, 9), 4, 0.85, required=True)
    fur.in_front(sofa, 'CoffeeTable', 4, 2, 0.45, gap=1)  # type: ignore[arg-type]
    lamps = side_table(fur, sofa, lamp=True) is not None
    if chance(fur, 0.5):
        side_table(fur, sofa, lamp=False)
    tv = dresser(fur, 5, 0.6, 1)
    if tv is not None:
        f = tv.frame
        b = f.box(f.width / 2 - 0.45, f.width / 2 + 0.45, f.depth - 0.12, f.depth - 0.04, 0, 0)
        fur.b.add('Television', (b.lo[0], b.lo[1], b.hi[0], b.hi[1]), 0.601, 0.55, tv.facing_deg,
                  parent=tv.obj.object_id)
    for _ in range(between(fur, 1, 2)):
        fur.wall_unit('ArmChair', 3, 3, 0.85)
    lamps |= maybe(fur, 0.6, 'FloorLamp', 1, 1, 1.6) is not None
    if not lamps and fur.wall_unit('FloorLamp', 1, 1, 1.6) is None:
        raise LayoutFailedError('no lamp in the living room')
    maybe(fur, 0.6, 'Shelf', 4, 2, 1.6, rows=1, levels=3)
    maybe(fur, 0.4, 'Cabinet', 2, 2, 0.9)
    maybe(fur, 0.3, 'Safe', 2, 2, 0.5)
    if chance(fur, 0.4):
        fur.free_unit('Ottoman', 2, 2, 0.4, ring=1)
    if chance(fur, 0.3):
        table_with_chairs(fur, (4, 5), (3, 3), (2, 4))
    maybe(fur, 0.7, 'GarbageCan', 1, 1, 0.4)
    paintings(fur, between(fur, 1, 2))
    windows(fur, between(fur, 1, 2))
    fur.clutter(['HousePlant', 'Box', 'BasketBall'], between(fur, 0, 2))


def bedroom(fur: Furnisher) -> None:
    door(fur)
    bed = fur.wall_unit('Bed', between(fur, 6, 8), 8, 1.0, required=True)
    lamps = side_table(fur, bed, lamp=True) is not None
    if chance(fur, 0.5):
        side_table(fur, bed, lamp=False)
    if chance(fur, 0.8):
        dresser(fur, between(fur, 4, 6), 0.9, 3)
    if chance(fur, 0.6):
        desk = fur.wall_unit('Desk', 5, 3, 0.75, rows=3)
        if desk is not None:
            fur.in_front(desk, 'Chair', 2, 2, 0.9)
            if chance(fur, 0.5):
                lamp_on(fur, desk)
                lamps = True
    lamps |= maybe(fur, 0.4, 'FloorLamp', 1, 1, 1.6) is not None
    if not lamps and fur.wall_unit('FloorLamp', 1, 1, 1.6) is None:
        raise LayoutFailedError('no lamp in the bedroom')
    maybe(fur, 0.5, 'Shelf', 4, 2, 1.6, rows=1, levels=3)
    maybe(fur, 0.3, 'ArmChair', 3, 3, 0.85)
    maybe(fur, 0.3, 'Safe', 2, 2, 0.5)
    maybe(fur, 0.6, 'LaundryHamper', 2, 2, 0.6)
    maybe(fur, 0.6, 'GarbageCan', 1, 1, 0.4)
    if chance(fur, 0.2):
        fur.free_unit('Ottoman', 2, 2, 0.4, ring=1)
    paintings(fur, between(fur, 0, 2))
    windows(fur, between(fur, 1, 2))
    fur.clutter(['BasketBall', 'TeddyBear', 'Box'], between(fur, 0, 2))


def bathroom(fur: Furnisher) -> None:
    door(fur)
    fur.wall_unit('BathtubBasin', between(fur, 6, 7), 3, 0.55, required=True)
    toilet = fur.wall_unit('Toilet', 2, 3, 0.75, required=True)
    _hanger_beside(fur, toilet)  # type: ignore[arg-type]
    length = between(fur, 2, 5)
    mods = plan_modules(fur.rng, length, ['sink'], ['cab', 'drw'])
    run = counter_run(fur, length, 2, 0.85, mods)
    assert run is not None  # required=True: a failure raises LayoutFailedError
    vanity = run[0]
    assert vanity.wall is not None  # a counter run stands against a wall
    fur.wall_fixture('Mirror', length, 1.1, 0.8, 0.02, max_below=1.0, at=(vanity.wall, vanity.t))
    if fur.wall_fixture('TowelHolder', 2, 1.1, 0.03, 0.08, max_below=1.0, need_front=True) is None:
        raise LayoutFailedError('no wall for the towel holder')
    fur.wall_fixture('HandTowelHolder', 1, 1.0, 0.03, 0.08, max_below=1.0, need_front=True)
    maybe(fur, 0.8, 'GarbageCan', 1, 1, 0.4)
    maybe(fur, 0.3, 'Shelf', 3, 1, 1.2, rows=1, levels=2)
    maybe(fur, 0.3, 'Cart', 2, 2, 0.8)
    windows(fur, between(fur, 0, 1))
    fur.clutter(['Plunger', 'ScrubBrush'], between(fur, 1, 2))


def _hanger_beside(fur: Furnisher, toilet: Placed) -> None:
    for t in (toilet.t - 1, toilet.t + 2):
        if 0 <= t < fur.plan.wall_length(toilet.wall):  # type: ignore[arg-type]
            got = fur.wall_fixture('ToiletPaperHanger', 1, 0.65, 0.04, 0.1, max_below=0.7,
                                   at=(toilet.wall, t))  # type: ignore[arg-type]
            if got is not None:
                return
    if fur.wall_fixture('ToiletPaperHanger', 1, 0.65, 0.04, 0.1, max_below=0.7,
                        need_front=True) is None:
        raise LayoutFailedError('no wall for the toilet paper hanger')


RECIPES: dict[str, Callable[[Furnisher], None]] = {
    'kitchen': kitchen, 'living_room': living_room, 'bedroom': bedroom, 'bathroom': bathroom,
}

__all__ = ['RECIPES', 'ROOM_CELLS', 'ROOM_HEIGHT_M', 'WALLS', 'FloorPlan']
