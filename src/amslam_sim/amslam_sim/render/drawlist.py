"""Which objects are drawn (and can be seen or touched), packed as arrays for the renderer.

Hidden: the held object and what it holds, contents of closed openable receptacles, and the room
shell's own objects (the renderer draws the shell as the room box).
"""

from __future__ import annotations

import numpy as np

from amslam_sim.render import textures
from amslam_sim.render.appearance import Appearance, colour_rows, texture_rows
from amslam_sim.render.renderer import PackedScene, colour_lut
from amslam_sim.render.surface import SurfaceTables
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


def pack(scene: Scene, look: Appearance | None = None) -> PackedScene:
    """Arrays of every drawn box with its instance id, the shell and the colour table: flat
    colours per type without ``look``, the varied appearance's materials and texture with it."""
    lo, hi, ids = [], [], []
    drawn = drawn_objects(scene)
    for obj in drawn:
        for box in obj.boxes:
            lo.append(box.lo)
            hi.append(box.hi)
            ids.append(obj.instance_id)
    shell = [scene.get(k) for k in shell_object_ids(scene)]
    types = {o.instance_id: o.object_type for o in scene.objects.values()}
    packed = PackedScene(
        lo=np.array(lo, dtype=np.float64).reshape(-1, 3),
        hi=np.array(hi, dtype=np.float64).reshape(-1, 3),
        ids=np.array(ids, dtype=np.int32),
        shell_lo=np.array(scene.shell.bounds.lo, dtype=np.float64),
        shell_hi=np.array(scene.shell.bounds.hi, dtype=np.float64),
        shell_ids=np.array([o.instance_id for o in shell], dtype=np.int32),
        lut=colour_lut(types) if look is None else np.zeros((0, 3), np.uint8),
    )
    if look is not None:
        n = max(types, default=0) + 1
        packed.lut, packed.surface = varied_tables(packed, drawn + shell, look, n)
    return packed


def varied_tables(packed: PackedScene, objects: list[SceneObject], look: Appearance,
                  n: int) -> tuple[np.ndarray, SurfaceTables]:
    """The varied colour table (rows ``(6 i + f) * LEVELS + level``) and texture tables, for
    instance ids < n, of the drawn ``objects`` (boxes and shell) of a packed scene. Texture
    origins are the corners of the objects' drawn boxes (the room's for the shell), so the
    texture moves with its object."""
    corner = np.full((n, 3), np.inf)
    np.minimum.at(corner, packed.ids, packed.lo)
    corner[packed.shell_ids] = packed.shell_lo
    materials = [(o.instance_id, look.material(o)) for o in objects]
    packed_rows = texture_rows([(i, m, corner[i]) for i, m in materials], n)
    return colour_rows(look, materials, n), SurfaceTables(packed_rows, textures.atlas())
