"""Typical sizes and vertical placement of ALFRED's fixed object classes in a replica.

Sizes are metres: ``width`` along the object's front, ``depth`` front to back. The vertical
rule says how the height in the objectId (the *anchor*, ``az`` metres above the floor) relates
to the object and to what lies in it. The offsets are measured on ALFRED's data: the height of
objects an expert picks up from a receptacle minus the receptacle's anchor height (for example
cabinet contents lie 0.32 m below the cabinet's anchor, drawer contents 0.05 m, counter-top
contents at the anchor, objects in a sink basin 0.02 m above its anchor).

Cabinet anchors lie on the cabinet's front: what lies in a cabinet is 0.04 to 0.40 m behind its
anchor (5th to 95th percentile), against -0.2 to +0.2 m around the anchor of a drawer, fridge,
microwave, shelf or sink.

``window``: heights (relative to the anchor when ``relative``, else above the floor) at which an
object can lie in or on the receptacle. ``level``: where its contents stand (same reference).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Template:
    width: float
    depth: float
    height: float
    window: tuple[float, float]
    level: float
    relative: bool = True
    floor_standing: bool = False
    reach_m: float = 0.25  # how far outside its nominal footprint contents may be assigned to it
    at_front: bool = False  # the anchor is on the front face (else at the footprint's centre)


_FLOOR = dict(relative=False, floor_standing=True)

TEMPLATES: dict[str, Template] = {
    # anchored on the floor; contents on top at a height learned from the data
    'ArmChair': Template(0.8, 0.8, 0.85, (0.2, 0.8), 0.42, **_FLOOR),
    'Sofa': Template(1.9, 0.9, 0.85, (0.2, 0.85), 0.45, reach_m=0.45, **_FLOOR),
    'Ottoman': Template(0.6, 0.6, 0.42, (0.2, 0.8), 0.42, **_FLOOR),
    'Bed': Template(1.6, 2.0, 0.95, (0.3, 1.0), 0.6, reach_m=0.5, **_FLOOR),
    'CoffeeTable': Template(1.0, 0.6, 0.45, (0.2, 0.75), 0.45, reach_m=0.35, **_FLOOR),
    'SideTable': Template(0.5, 0.5, 0.7, (0.3, 1.1), 0.65, **_FLOOR),
    'DiningTable': Template(1.4, 0.9, 0.8, (0.5, 1.15), 0.8, reach_m=0.45, **_FLOOR),
    'Desk': Template(1.2, 0.6, 0.75, (0.5, 1.15), 0.75, reach_m=0.35, **_FLOOR),
    'Dresser': Template(1.2, 0.5, 0.85, (0.5, 1.4), 0.85, reach_m=0.3, **_FLOOR),
    'TVStand': Template(1.2, 0.5, 0.6, (0.3, 1.0), 0.6, reach_m=0.3, **_FLOOR),
    'Cart': Template(0.6, 0.5, 0.86, (0.1, 1.0), 0.86, **_FLOOR),
    'Toilet': Template(0.45, 0.7, 1.04, (0.3, 1.15), 1.04, **_FLOOR),
    'Fridge': Template(0.75, 0.75, 1.8, (0.1, 1.7), 0.12, **_FLOOR),
    'GarbageCan': Template(0.32, 0.32, 0.4, (-0.05, 0.35), 0.03, reach_m=0.1, **_FLOOR),
    'LaundryHamper': Template(0.45, 0.35, 0.6, (-0.05, 0.6), 0.03, reach_m=0.1, **_FLOOR),
    'FloorLamp': Template(0.35, 0.35, 1.6, (0.0, 0.0), 0.0, **_FLOOR),
    'BathtubBasin': Template(1.5, 0.75, 0.55, (-0.45, 0.15), -0.2, floor_standing=True),
    # anchored at their top surface
    'CounterTop': Template(2.0, 0.65, 0.0, (-0.1, 0.1), 0.0, reach_m=0.0),
    'StoveBurner': Template(0.24, 0.24, 0.02, (-0.04, 0.1), 0.0, reach_m=0.05),
    'Shelf': Template(0.8, 0.35, 0.03, (-0.08, 0.05), 0.0, reach_m=0.15),
    # anchored near their middle
    'Cabinet': Template(0.5, 0.45, 0.84, (-0.6, 0.1), -0.35, at_front=True),
    'Drawer': Template(0.5, 0.5, 0.2, (-0.16, 0.03), -0.07, reach_m=0.1),
    # anchored at their base (standing on something), or near the rim (basins)
    'SinkBasin': Template(0.5, 0.4, 0.22, (-0.3, 0.03), -0.17, reach_m=0.1),
    'Microwave': Template(0.5, 0.38, 0.32, (0.0, 0.3), 0.12, reach_m=0.1),
    'CoffeeMachine': Template(0.25, 0.3, 0.35, (0.0, 0.15), 0.05, reach_m=0.1),
    'Toaster': Template(0.28, 0.18, 0.2, (0.0, 0.2), 0.1, reach_m=0.05),
    'Safe': Template(0.45, 0.45, 0.45, (0.0, 0.45), 0.04, reach_m=0.1),
    'DeskLamp': Template(0.18, 0.18, 0.45, (0.0, 0.0), 0.0),
    'Faucet': Template(0.06, 0.2, 0.25, (0.0, 0.0), 0.0),
    # hung on a wall at the anchor height
    'HandTowelHolder': Template(0.22, 0.08, 0.04, (-0.4, 0.08), 0.02, reach_m=0.1),
    'TowelHolder': Template(0.5, 0.08, 0.04, (-0.5, 0.08), 0.02, reach_m=0.1),
    'ToiletPaperHanger': Template(0.16, 0.1, 0.04, (-0.4, 0.08), 0.02, reach_m=0.1),
}
DEFAULT = Template(0.4, 0.4, 0.4, (0.0, 0.4), 0.0)

# Furniture that other fixed objects (drawers, cabinets, sinks, burners) are built into.
HOSTS: tuple[str, ...] = ('CounterTop', 'Dresser', 'Desk', 'SideTable', 'TVStand', 'Shelf',
                          'DiningTable', 'CoffeeTable')
EMBEDDED: tuple[str, ...] = ('Drawer', 'Cabinet')


def template(object_type: str) -> Template:
    return TEMPLATES.get(object_type, DEFAULT)
