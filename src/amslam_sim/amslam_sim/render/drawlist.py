"""Which objects are drawn (and can be seen or touched), packed as arrays for the renderer.

Hidden: the held object and what it holds, contents of closed openable receptacles, and the room
shell's own objects (the renderer draws the shell as the room box).
"""

from __future__ import annotations

import numpy as np

from amslam_sim.render.renderer import PackedScene, colour_lut
from amslam_sim.world.scene import Scene, SceneObject


def is_hidden(scene: Scene, obj: SceneObject) -> bool:
    """True when the object is held, inside something held, or inside a closed receptacle."""
    if obj.is_picked_up:
        return True
    for anc in scene.ancestors(obj.object_id):
        if anc.is_picked_up or (anc.kind.openable and not anc.is_open):
            return True
    return False


def shell_object_ids(scene: Scene) -> tuple[str, ...]:
    s = scene.shell
    return (s.wall_east, s.wall_west, s.wall_north, s.wall_south, s.ceiling, s.floor)


def drawn_objects(scene: Scene) -> list[SceneObject]:
    """Objects drawn as boxes, in scene order."""
    shell = set(shell_object_ids(scene))
    return [o for o in scene.objects.values()
            if o.object_id not in shell and not is_hidden(scene, o)]


def pack(scene: Scene) -> PackedScene:
    """Arrays of every drawn box with its instance id, the shell and the colour table."""
    lo, hi, ids = [], [], []
    for obj in drawn_objects(scene):
        for box in obj.boxes:
            lo.append(box.lo)
            hi.append(box.hi)
            ids.append(obj.instance_id)
    shell_ids = np.array([scene.get(k).instance_id for k in shell_object_ids(scene)],
                         dtype=np.int32)
    types = {o.instance_id: o.object_type for o in scene.objects.values()}
    return PackedScene(
        lo=np.array(lo, dtype=np.float64).reshape(-1, 3),
        hi=np.array(hi, dtype=np.float64).reshape(-1, 3),
        ids=np.array(ids, dtype=np.int32),
        shell_lo=np.array(scene.shell.bounds.lo, dtype=np.float64),
        shell_hi=np.array(scene.shell.bounds.hi, dtype=np.float64),
        shell_ids=shell_ids,
        lut=colour_lut(types),
    )
