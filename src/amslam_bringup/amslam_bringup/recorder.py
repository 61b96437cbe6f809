"""--record-dir: the episode's frames and a picture of the final map, trajectory and waypoints."""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from amslam_common.conversions import from_image_msg

CELL_PX = 16


def class_colour(index: int) -> tuple[int, int, int]:
    """A stable, distinct BGR colour per map channel."""
    hue = (index * 47) % 180
    hsv = np.uint8([[[hue, 200, 230]]])
    b, g, r = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)[0, 0]
    return int(b), int(g), int(r)


def draw_map(confidences: np.ndarray, class_names: list[str],
             trajectory: list[tuple[int, int, int]], waypoints: list[dict[str, Any]]) -> np.ndarray:
    """BGR picture of a [C, H, W] semantic map: navigable grey, the most confident class in its
    colour, the trajectory in white, waypoints as arrows with their source."""
    channels, height, width = confidences.shape
    picture = np.full((height, width, 3), 40, np.uint8)
    navigable = confidences[-1] > 0.5
    picture[navigable] = (170, 170, 170)
    objects = confidences[:-1]
    best = objects.argmax(axis=0)
    present = objects.max(axis=0) > 0.5
    for c in range(channels - 1):
        picture[present & (best == c)] = class_colour(c)
    picture = cv2.resize(picture, (width * CELL_PX, height * CELL_PX),
                         interpolation=cv2.INTER_NEAREST)
    centre = [(c * CELL_PX + CELL_PX // 2, r * CELL_PX + CELL_PX // 2) for r, c, _ in trajectory]
    for a, b in itertools.pairwise(centre):
        cv2.line(picture, a, b, (255, 255, 255), 2)
    for point in centre[:1]:
        cv2.circle(picture, point, 5, (0, 255, 0), -1)
    for wp in waypoints:
        _arrow(picture, wp['row'], wp['col'], wp['rotation'], (0, 215, 255))
        cv2.putText(picture, wp.get('label', ''), (wp['col'] * CELL_PX, wp['row'] * CELL_PX - 3),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 215, 255), 1, cv2.LINE_AA)
    _legend(picture, class_names, confidences)
    return picture


def _arrow(picture: np.ndarray, row: int, col: int, rotation: int,
           colour: tuple[int, int, int]) -> None:
    forward = {0: (-1, 0), 90: (0, 1), 180: (1, 0), 270: (0, -1)}[rotation % 360]
    cx, cy = col * CELL_PX + CELL_PX // 2, row * CELL_PX + CELL_PX // 2
    tip = (cx + forward[1] * CELL_PX, cy + forward[0] * CELL_PX)
    cv2.arrowedLine(picture, (cx, cy), tip, colour, 2, tipLength=0.4)


def _legend(picture: np.ndarray, class_names: list[str], confidences: np.ndarray) -> None:
    y = 14
    for c, name in enumerate(class_names[:-1]):
        if confidences[c].max() <= 0.5:
            continue
        cv2.rectangle(picture, (4, y - 9), (14, y + 1), class_colour(c), -1)
        cv2.putText(picture, name, (18, y), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1,
                    cv2.LINE_AA)
        y += 14


class EpisodeRecorder:
    """Subscribes to the camera, the agent state and the map while an episode runs."""

    def __init__(self, probe: Any, out_dir: Path) -> None:
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Image

        from amslam_msgs.msg import AgentState, SemanticMap

        self.out_dir = out_dir
        (out_dir / 'frames').mkdir(parents=True, exist_ok=True)
        self.states: list[Any] = []
        self.latest_map: Any = None
        self._frames = 0
        steps = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        probe.create_subscription(Image, '/camera/image_raw', self._on_image, steps)
        probe.create_subscription(AgentState, '/amslam/agent_state', self.states.append, steps)
        probe.create_subscription(SemanticMap, '/amslam/semantic_map', self._on_map, latched)

    def _on_image(self, msg: Any) -> None:
        rgb = from_image_msg(msg, 'rgb8')
        path = self.out_dir / 'frames' / f'{self._frames:04d}.png'
        cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        self._frames += 1

    def _on_map(self, msg: Any) -> None:
        self.latest_map = msg

    def finish(self, executor: Any, result: dict[str, Any]) -> None:
        """Let the last messages arrive, then write map.png and trajectory.json."""
        for _ in range(20):
            executor.spin_once(timeout_sec=0.05)
        trajectory = self._trajectory()
        (self.out_dir / 'trajectory.json').write_text(json.dumps(trajectory) + '\n')
        if self.latest_map is not None:
            info = self.latest_map.info
            conf = np.asarray(self.latest_map.confidences, np.float32).reshape(
                len(self.latest_map.class_names), info.height, info.width)
            waypoints = [dict(w, label=w.get('target', '')) for w in result.get('waypoints', [])]
            picture = draw_map(conf, list(self.latest_map.class_names),
                               [(r, c, rot) for r, c, rot in trajectory], waypoints)
            cv2.imwrite(str(self.out_dir / 'map.png'), picture)

    def _trajectory(self) -> list[tuple[int, int, int]]:
        """Agent poses in the map frame (start pose at the centre, facing up)."""
        from amslam_mapping.map_frame import WorldPose, world_to_map

        starts = [i for i, s in enumerate(self.states) if s.step_count == 0]
        states = self.states[starts[-1]:] if starts else self.states
        if not states:
            return []
        first = states[0]
        start = WorldPose(first.x, first.y, first.rotation)
        poses = []
        for state in states:
            pose = world_to_map(WorldPose(state.x, state.y, state.rotation), start)
            poses.append((int(pose.row), int(pose.col), int(pose.rot)))
        return poses
