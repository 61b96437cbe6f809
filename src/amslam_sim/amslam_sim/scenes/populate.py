"""Small objects on and in the receptacles of a furnished room (the arrangement of a scene).

Drawn from the arrangement stream only: the same layout gets a new arrangement per split / seed.
Every scene of a room type holds at least one of each of its task-relevant types (``MUST``);
further objects (several instances of a type happen) fill receptacles by ``FILL``.
"""

from __future__ import annotations

import numpy as np

from amslam_common.objects import MOVABLE_RECEPTACLES, kind
from amslam_sim.actions.placement import find_placement
from amslam_sim.world.catalogue import accepts
from amslam_sim.world.scene import Scene, SceneObject
from amslam_sim.world.scene_builder import make_object

MUST: dict[str, tuple[str, ...]] = {
    'kitchen': ('Apple', 'Bread', 'Egg', 'Lettuce', 'Potato', 'Tomato', 'Bowl', 'Cup', 'Mug',
                'Plate', 'Pan', 'Pot', 'Knife', 'ButterKnife', 'Fork', 'Spoon', 'Spatula',
                'DishSponge', 'SaltShaker', 'SoapBottle'),
    'living_room': ('RemoteControl', 'KeyChain', 'CreditCard', 'Newspaper', 'Book', 'Laptop',
                    'Vase', 'Statue', 'Box', 'Pillow', 'Watch', 'CellPhone', 'TissueBox'),
    'bedroom': ('Book', 'CellPhone', 'CD', 'Pencil', 'Pen', 'AlarmClock', 'KeyChain', 'Laptop',
                'Pillow', 'CreditCard', 'Mug', 'BaseballBat', 'TennisRacket'),
    'bathroom': ('SoapBar', 'SoapBottle', 'ToiletPaper', 'Towel', 'HandTowel', 'Cloth',
                 'SprayBottle', 'Candle', 'TissueBox'),
}
EXTRA: dict[str, tuple[str, ...]] = {
    'kitchen': ('Kettle', 'Ladle', 'PepperShaker', 'WineBottle', 'Glassbottle', 'PaperTowelRoll',
                'CellPhone', 'CreditCard', 'Vase', 'Statue', 'Book'),
    'living_room': ('Candle', 'WateringCan', 'Plate', 'Bowl', 'Mug', 'Pen', 'Pencil', 'CD',
                    'Newspaper', 'Statue'),
    'bedroom': ('Watch', 'Box', 'Cloth', 'TissueBox', 'Vase', 'Statue', 'Bowl', 'Candle',
                'TeddyBear', 'BasketBall'),
    'bathroom': ('DishSponge', 'ToiletPaper', 'SoapBar', 'Candle', 'SprayBottle', 'Cloth',
                 'TissueBox'),
}
# Receptacle type -> (probability of holding anything, most objects it gets).
FILL: dict[str, tuple[float, int]] = {
    'CounterTop': (1.0, 6), 'DiningTable': (1.0, 5), 'CoffeeTable': (0.9, 3),
    'SideTable': (0.8, 2), 'Desk': (0.9, 4), 'Dresser': (0.9, 4), 'Shelf': (0.9, 5),
    'Cabinet': (0.5, 2), 'Drawer': (0.4, 1), 'Fridge': (1.0, 6), 'Microwave': (0.3, 1),
    'SinkBasin': (0.4, 2), 'StoveBurner': (0.4, 1), 'CoffeeMachine': (0.5, 1),
    'GarbageCan': (0.3, 1), 'Toilet': (0.5, 2), 'Sofa': (0.6, 2), 'ArmChair': (0.4, 1),
    'Ottoman': (0.4, 1), 'Bed': (1.0, 3), 'Safe': (0.5, 1), 'Cart': (0.7, 2),
    'BathtubBasin': (0.3, 1), 'LaundryHamper': (0.5, 1), 'TowelHolder': (1.0, 1),
    'HandTowelHolder': (1.0, 1), 'ToiletPaperHanger': (0.9, 1),
}
IN_MOVABLE_P = 0.25
FLAT_M, FLAT_MAX_Z_M = 0.06, 1.3  # objects flatter than this never go on surfaces above that
DIRTY_P = 0.3
_HIDDEN_WEIGHT = 0.35  # must-have objects go into closed receptacles less often


def spawn(scene: Scene, rng: np.random.Generator, object_type: str,
          receptacle: SceneObject) -> SceneObject | None:
    """Put a new object of a type at a random free spot of the receptacle (None if no room)."""
    size = kind(object_type).size
    high = FLAT_MAX_Z_M if size[2] < FLAT_M else None   # flat things out of sight up high
    spot = find_placement(scene, receptacle, size, rng=rng, max_z=high)
    if spot is None:
        return None
    states = {'is_dirty': bool(rng.random() < DIRTY_P)} if kind(object_type).dirtyable else {}
    obj = make_object(object_type, spot.footprint, spot.z, spot.size[2], 0,
                      parent=receptacle.object_id, states=states, taken=scene.objects)
    return scene.add(obj)


def fixed_receptacles(scene: Scene) -> list[SceneObject]:
    return [o for o in scene.objects.values()
            if o.kind.receptacle and not o.kind.movable_receptacle and o.surfaces]


def populate(scene: Scene, rng: np.random.Generator) -> None:
    """Add the room's small objects."""
    room = scene.room_type
    receptacles = fixed_receptacles(scene)
    for object_type in MUST[room]:
        _spawn_somewhere(scene, rng, object_type, receptacles)
    pool = MUST[room] + EXTRA[room]
    for recep in receptacles:
        p, most = FILL.get(recep.object_type, (0.0, 0))
        options = [t for t in pool if accepts(recep.object_type, t)]
        if options and rng.random() < p:
            for _ in range(int(rng.integers(1, most + 1))):
                spawn(scene, rng, options[int(rng.integers(len(options)))], recep)
    _fill_movables(scene, rng, pool)


def _spawn_somewhere(scene: Scene, rng: np.random.Generator, object_type: str,
                     receptacles: list[SceneObject]) -> SceneObject | None:
    options = [r for r in receptacles if accepts(r.object_type, object_type)]
    if not options:
        return None
    w = np.array([_HIDDEN_WEIGHT if r.kind.openable else 1.0 for r in options])
    for k in rng.choice(len(options), size=len(options), replace=False, p=w / w.sum()):
        obj = spawn(scene, rng, object_type, options[int(k)])
        if obj is not None:
            return obj
    return None


def _fill_movables(scene: Scene, rng: np.random.Generator, pool: tuple[str, ...]) -> None:
    movables = [o for o in list(scene.objects.values())
                if o.object_type in MOVABLE_RECEPTACLES and o.object_type != 'Box']
    for recep in movables:
        options = [t for t in pool if accepts(recep.object_type, t)
                   and t not in MOVABLE_RECEPTACLES]
        if options and rng.random() < IN_MOVABLE_P:
            spawn(scene, rng, options[int(rng.integers(len(options)))], recep)
