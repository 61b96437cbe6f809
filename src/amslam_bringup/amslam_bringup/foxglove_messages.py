"""The Foxglove bridge's messages (foxglove-sdk schemas): camera images (RawImage), pictures
(CompressedImage, PNG) and the 3D panel's geometry of :mod:`amslam_bringup.foxglove_views`.
No rclpy.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np
from foxglove.messages import (
    ArrowPrimitive,
    Color,
    CompressedImage,
    FrameTransform,
    FrameTransforms,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    Quaternion,
    RawImage,
    SceneEntity,
    SceneUpdate,
    TextPrimitive,
    Timestamp,
    Vector3,
)

from amslam_bringup.foxglove_views import (
    MAP_FRAME,
    ODOM_FRAME,
    EpisodeTrack,
    Marker,
    Transform,
    ViewError,
    agent_marker,
    trajectory_points,
    waypoint_markers,
    yaw_quaternion,
)

TRAJECTORY_COLOUR = Color(r=0.0, g=0.63, b=0.9, a=1.0)      # the recorder's TRAJECTORY (BGR)
WAYPOINT_COLOUR = Color(r=1.0, g=0.78, b=0.0, a=1.0)        # the recorder's WAYPOINT (BGR)
BYTES_PER_PIXEL = {'rgb8': 3, 'bgr8': 3, 'mono8': 1, '32FC1': 4, '32SC1': 4, 'rgba8': 4,
                   'bgra8': 4, 'mono16': 2, '16UC1': 2}


def timestamp(stamp_ns: int) -> Timestamp:
    return Timestamp(int(stamp_ns) // 1_000_000_000, int(stamp_ns) % 1_000_000_000)


def camera_message(height: int, width: int, encoding: str, step: int, data: bytes,
                   stamp: int, frame_id: str) -> RawImage:
    """A foxglove RawImage of an Image message's fields; ViewError when the sizes disagree."""
    per_pixel = BYTES_PER_PIXEL.get(encoding)
    if per_pixel is None:
        raise ViewError(f"image encoding '{encoding}' is not shown (known: "
                        f"{', '.join(BYTES_PER_PIXEL)})")
    if height <= 0 or width <= 0 or step < width * per_pixel or len(data) < step * height:
        raise ViewError(f'image {width}x{height} {encoding}, step {step}, has {len(data)} bytes')
    return RawImage(timestamp=timestamp(stamp), frame_id=frame_id, width=int(width),
                    height=int(height), encoding=encoding, step=int(step), data=bytes(data))


def picture_message(rgb: np.ndarray, stamp: int, frame_id: str = MAP_FRAME) -> CompressedImage:
    """A foxglove CompressedImage (PNG: lossless, small for flat-coloured pictures) of an
    ``uint8 [H, W, 3]`` RGB array."""
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ViewError(f'expected uint8 [H, W, 3], got {rgb.dtype} {rgb.shape}')
    ok, png = cv2.imencode('.png', cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_PNG_COMPRESSION, 1])
    if not ok:
        raise ViewError(f'PNG encoding of a {rgb.shape} picture failed')
    return CompressedImage(timestamp=timestamp(stamp), frame_id=frame_id, data=png.tobytes(),
                           format='png')


def _quaternion(q: tuple[float, float, float, float]) -> Quaternion:
    return Quaternion(x=q[0], y=q[1], z=q[2], w=q[3])


def _pose(x: float, y: float, yaw: float, z: float = 0.0) -> Pose:
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=_quaternion(yaw_quaternion(yaw)))


def _arrow(marker: Marker, colour: Color, z: float) -> ArrowPrimitive:
    return ArrowPrimitive(pose=_pose(marker.x, marker.y, marker.yaw, z), shaft_length=0.2,
                          shaft_diameter=0.06, head_length=0.1, head_diameter=0.15, color=colour)


def transforms_message(found: Sequence[Transform], stamp: int) -> FrameTransforms:
    return FrameTransforms(transforms=[FrameTransform(
        timestamp=timestamp(stamp), parent_frame_id=t.parent, child_frame_id=t.child,
        translation=Vector3(x=t.x, y=t.y, z=0.0), rotation=_quaternion(t.quaternion))
        for t in found])


def trajectory_scene(track: EpisodeTrack, stamp: int) -> SceneUpdate:
    """The agent's path (frame ``odom``) and an arrow at its last pose."""
    points = [Point3(x=x, y=y, z=0.05) for x, y in trajectory_points(track)]
    marker = agent_marker(track)
    lines = [LinePrimitive(type=LinePrimitiveLineType.LineStrip, thickness=0.04,
                           points=points, color=TRAJECTORY_COLOUR)] if len(points) > 1 else []
    arrows = [] if marker is None else [_arrow(marker, TRAJECTORY_COLOUR, 0.05)]
    return SceneUpdate(entities=[SceneEntity(
        timestamp=timestamp(stamp), frame_id=ODOM_FRAME, id='trajectory', lines=lines,
        arrows=arrows)])


def waypoint_scene(track: EpisodeTrack, stamp: int) -> SceneUpdate:
    """An arrow and a number per planned waypoint (frame ``map``)."""
    markers = waypoint_markers(track)
    texts = [TextPrimitive(pose=_pose(m.x, m.y, 0.0, 0.4), billboard=True, font_size=14.0,
                           scale_invariant=True, color=WAYPOINT_COLOUR, text=m.label)
             for m in markers]
    return SceneUpdate(entities=[SceneEntity(
        timestamp=timestamp(stamp), frame_id=MAP_FRAME, id='waypoints',
        arrows=[_arrow(m, WAYPOINT_COLOUR, 0.1) for m in markers], texts=texts)])
