"""--record-dir: the episode's frames, a picture of the final map, trajectory and waypoints, and
its bag.

Writes into the folder: ``bag/`` (the graph's topics as a rosbag2 bag in MCAP storage, see
:mod:`amslam_bringup.episode_bag`; a bag left there by an earlier run is replaced),
``frames/NNNN.png`` (every camera image, in order) with
``frames/index.jsonl`` (per image: file, stamp, step, action, success), ``trajectory.json``
(the agent's map poses ``[row, col, rot]``, start first) and ``map.png``: the final map (cells
free / not navigable / never observed from ``/map``, the most confident object class in its
colour), the trajectory, the start and end poses and the numbered waypoints, with a side panel
naming the episode, the classes, the symbols and every waypoint.
"""

from __future__ import annotations

import itertools
import json
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from amslam_bringup.episode_bag import EpisodeBag
from amslam_common.conversions import from_image_msg

CELL_PX = 16
PANEL_PX = 300
MARGIN_PX = 24
CELLS_PER_M = 4
FONT = cv2.FONT_HERSHEY_SIMPLEX
# BGR colours
UNKNOWN = (38, 38, 38)
BLOCKED = (95, 95, 95)
FREE = (215, 215, 215)
GRID = (0, 0, 0)
TRAJECTORY = (230, 160, 0)
START = (255, 255, 255)
END = (255, 255, 255)
WAYPOINT = (0, 200, 255)
TEXT = (235, 235, 235)
BACKGROUND = (20, 20, 20)
Pose = tuple[int, int, int]


def class_colour(index: int) -> tuple[int, int, int]:
    """A stable, distinct BGR colour per map channel."""
    hue = (index * 47) % 180
    hsv = np.array([[[hue, 210, 235]]], dtype=np.uint8)
    b, g, r = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)[0, 0]
    return int(b), int(g), int(r)


@dataclass
class MapPicture:
    """What the picture shows; :func:`draw_map` turns it into a BGR image."""

    confidences: np.ndarray                       # [C, H, W], last channel navigable
    class_names: list[str]
    trajectory: list[Pose] = field(default_factory=list)
    waypoints: list[dict[str, Any]] = field(default_factory=list)
    occupancy: np.ndarray | None = None           # [H, W] map order: 0 free, 100, -1 unknown
    title: list[str] = field(default_factory=list)


def _cell_colours(pic: MapPicture) -> np.ndarray:
    conf = pic.confidences
    _, height, width = conf.shape
    cells = np.empty((height, width, 3), np.uint8)
    if pic.occupancy is not None:
        occ = np.asarray(pic.occupancy)
        cells[:] = UNKNOWN
        cells[occ == 100] = BLOCKED
        cells[occ == 0] = FREE
    else:
        observed = conf.max(axis=0) > 0
        cells[:] = UNKNOWN
        cells[observed] = BLOCKED
        cells[conf[-1] > 0.5] = FREE
    objects = conf[:-1]
    best = objects.argmax(axis=0)
    present = objects.max(axis=0) > 0.5
    for c in range(objects.shape[0]):
        cells[present & (best == c)] = class_colour(c)
    return cells


def _centre(row: int, col: int) -> tuple[int, int]:
    return (MARGIN_PX + col * CELL_PX + CELL_PX // 2, MARGIN_PX + row * CELL_PX + CELL_PX // 2)


def _arrow(picture: np.ndarray, pose: Pose, colour: tuple[int, int, int],
           thickness: int = 2) -> None:
    row, col, rotation = pose
    forward = {0: (-1, 0), 90: (0, 1), 180: (1, 0), 270: (0, -1)}[rotation % 360]
    cx, cy = _centre(row, col)
    tail = (cx - forward[1] * CELL_PX // 2, cy - forward[0] * CELL_PX // 2)
    tip = (cx + forward[1] * CELL_PX * 3 // 4, cy + forward[0] * CELL_PX * 3 // 4)
    cv2.arrowedLine(picture, tail, tip, (0, 0, 0), thickness + 2, cv2.LINE_AA, tipLength=0.5)
    cv2.arrowedLine(picture, tail, tip, colour, thickness, cv2.LINE_AA, tipLength=0.5)


def _label(picture: np.ndarray, text: str, at: tuple[int, int], colour: tuple[int, int, int],
           scale: float = 0.45) -> None:
    cv2.putText(picture, text, at, FONT, scale, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(picture, text, at, FONT, scale, colour, 1, cv2.LINE_AA)


def _draw_grid(picture: np.ndarray, height: int, width: int) -> None:
    for k in range(height + 1):
        y = MARGIN_PX + k * CELL_PX
        shade = 70 if k % CELLS_PER_M == 0 else 0
        if shade or k in (0, height):
            cv2.line(picture, (MARGIN_PX, y), (MARGIN_PX + width * CELL_PX, y),
                     (shade, shade, shade), 1)
    for k in range(width + 1):
        x = MARGIN_PX + k * CELL_PX
        shade = 70 if k % CELLS_PER_M == 0 else 0
        if shade or k in (0, width):
            cv2.line(picture, (x, MARGIN_PX), (x, MARGIN_PX + height * CELL_PX),
                     (shade, shade, shade), 1)


def _draw_path(picture: np.ndarray, trajectory: Sequence[Pose]) -> None:
    points = [_centre(r, c) for r, c, _ in trajectory]
    for a, b in itertools.pairwise(points):
        if a != b:
            cv2.line(picture, a, b, TRAJECTORY, 2, cv2.LINE_AA)
    if trajectory:
        cv2.circle(picture, points[0], 7, (0, 0, 0), -1, cv2.LINE_AA)
        cv2.circle(picture, points[0], 6, START, -1, cv2.LINE_AA)
        _label(picture, 'S', (points[0][0] - 4, points[0][1] + 4), (0, 0, 0), 0.35)


def _draw_end(picture: np.ndarray, trajectory: Sequence[Pose]) -> None:
    """The final pose: a white frame around its cell (visible over a waypoint) and an arrow."""
    if not trajectory:
        return
    row, col, _ = trajectory[-1]
    x0, y0 = MARGIN_PX + col * CELL_PX, MARGIN_PX + row * CELL_PX
    cv2.rectangle(picture, (x0 - 2, y0 - 2), (x0 + CELL_PX + 1, y0 + CELL_PX + 1), (0, 0, 0), 3)
    cv2.rectangle(picture, (x0 - 2, y0 - 2), (x0 + CELL_PX + 1, y0 + CELL_PX + 1), END, 1)
    _arrow(picture, trajectory[-1], END, 1)


def _draw_waypoints(picture: np.ndarray, waypoints: Sequence[dict[str, Any]]) -> None:
    """An arrow per waypoint; the numbers of the waypoints of one cell in one label."""
    numbers: dict[tuple[int, int], list[str]] = {}
    for k, wp in enumerate(waypoints, 1):
        pose = (int(wp['row']), int(wp['col']), int(wp['rotation']))
        _arrow(picture, pose, WAYPOINT)
        numbers.setdefault((pose[0], pose[1]), []).append(str(k))
    for (row, col), names in numbers.items():
        x, y = _centre(row, col)
        _label(picture, ','.join(names), (x + CELL_PX // 2 + 2, y - CELL_PX // 2), WAYPOINT,
               0.5)


def _wrap(text: str, width: int = 40) -> list[str]:
    lines, line = [], ''
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f'{line} {word}'.strip()
    return [*lines, line] if line else lines


class _Panel:
    """Lines of text and swatches down the side panel."""

    def __init__(self, picture: np.ndarray, x: int) -> None:
        self.picture, self.x, self.y = picture, x, MARGIN_PX

    def text(self, text: str, colour: tuple[int, int, int] = TEXT, scale: float = 0.42) -> None:
        self.y += 16
        if self.y < self.picture.shape[0] - 4:
            cv2.putText(self.picture, text, (self.x, self.y), FONT, scale, colour, 1, cv2.LINE_AA)

    def swatch(self, colour: tuple[int, int, int], text: str) -> None:
        self.y += 16
        if self.y < self.picture.shape[0] - 4:
            cv2.rectangle(self.picture, (self.x, self.y - 10), (self.x + 12, self.y + 1),
                          colour, -1)
            cv2.putText(self.picture, text, (self.x + 18, self.y), FONT, 0.42, TEXT, 1,
                        cv2.LINE_AA)

    def gap(self) -> None:
        self.y += 8


def _draw_panel(picture: np.ndarray, pic: MapPicture, x: int) -> None:
    panel = _Panel(picture, x)
    for line in pic.title:
        for part in _wrap(line):
            panel.text(part)
    panel.gap()
    panel.swatch(FREE, 'free (navigable)')
    panel.swatch(BLOCKED, 'observed, not navigable')
    panel.swatch(UNKNOWN, 'never observed')
    panel.swatch(TRAJECTORY, 'trajectory')
    panel.swatch(START, 'S: start (faces up), white frame: end pose')
    panel.swatch(WAYPOINT, 'waypoints (numbered)')
    panel.gap()
    seen = [(c, name) for c, name in enumerate(pic.class_names[:-1])
            if pic.confidences[c].max() > 0.5]
    panel.text('objects on the map:' if seen else 'no object on the map yet')
    for c, name in seen:
        panel.swatch(class_colour(c), name)
    if pic.waypoints:
        panel.gap()
        panel.text('waypoints (row, col, rot, horizon):')
    for k, wp in enumerate(pic.waypoints, 1):
        h = wp.get('horizon', -1000)
        horizon = '?' if h == -1000 else str(h)
        target = wp.get('target') or _target_of(wp)
        target = f' {target}' if target else ''
        panel.text(f"{k}{target}: ({wp['row']}, {wp['col']}, {wp['rotation']}, {horizon}) "
                   f"{wp.get('source', '')}", WAYPOINT)


def draw_map(pic: MapPicture) -> np.ndarray:
    """BGR picture of the map (CELL_PX per cell, 1 m grid lines) with a side panel."""
    _, height, width = pic.confidences.shape
    map_w, map_h = width * CELL_PX, height * CELL_PX
    picture = np.full((map_h + 3 * MARGIN_PX, map_w + 2 * MARGIN_PX + PANEL_PX, 3), BACKGROUND,
                      np.uint8)
    cells = cv2.resize(_cell_colours(pic), (map_w, map_h), interpolation=cv2.INTER_NEAREST)
    picture[MARGIN_PX:MARGIN_PX + map_h, MARGIN_PX:MARGIN_PX + map_w] = cells
    _draw_grid(picture, height, width)
    _draw_path(picture, pic.trajectory)
    _draw_waypoints(picture, pic.waypoints)
    _draw_end(picture, pic.trajectory)
    bar_y = MARGIN_PX + map_h + 16
    cv2.line(picture, (MARGIN_PX, bar_y), (MARGIN_PX + CELLS_PER_M * CELL_PX, bar_y), TEXT, 2)
    _label(picture, '1 m (grid lines every metre; start faces up)',
           (MARGIN_PX + CELLS_PER_M * CELL_PX + 8, bar_y + 5), TEXT, 0.4)
    _draw_panel(picture, pic, MARGIN_PX * 2 + map_w)
    return picture


def title_lines(result: dict[str, Any]) -> list[str]:
    """The panel's heading: episode, task, variant, outcome."""
    verdict = 'SUCCESS' if result.get('success') else 'FAILURE'
    return [f"{result.get('split', '?')}/{result.get('index', '?')} [{result.get('variant', '?')}]",
            str(result.get('task_type', '')), str(result.get('goal', '')),
            f"{verdict}: goal conditions {result.get('goal_conditions_met', '?')}/"
            f"{result.get('goal_conditions_total', '?')}, {result.get('steps', '?')} steps"]


class EpisodeRecorder:
    """Subscribes to the camera, the agent state and the maps while an episode runs."""

    def __init__(self, probe: Any, out_dir: Path) -> None:
        from nav_msgs.msg import OccupancyGrid
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Image

        from amslam_msgs.msg import AgentState, SemanticMap

        self.out_dir = out_dir
        (out_dir / 'frames').mkdir(parents=True, exist_ok=True)
        self.bag = EpisodeBag(probe, replace_old_bag(out_dir / 'bag'))
        self.states: list[Any] = []
        self.frame_stamps: list[int] = []
        self.latest_map: Any = None
        self.latest_grid: Any = None
        steps = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        probe.create_subscription(Image, '/camera/image_raw', self._on_image, steps)
        probe.create_subscription(AgentState, '/amslam/agent_state', self.states.append, steps)
        probe.create_subscription(SemanticMap, '/amslam/semantic_map', self._on_map, latched)
        probe.create_subscription(OccupancyGrid, '/map', self._on_grid, latched)

    def _on_image(self, msg: Any) -> None:
        rgb = from_image_msg(msg, 'rgb8')
        path = self.out_dir / 'frames' / f'{len(self.frame_stamps):04d}.png'
        cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        self.frame_stamps.append(_stamp(msg.header))

    def _on_map(self, msg: Any) -> None:
        self.latest_map = msg

    def _on_grid(self, msg: Any) -> None:
        self.latest_grid = msg

    def finish(self, executor: Any, result: dict[str, Any]) -> None:
        """Let the last messages arrive, then write the bag, the index, trajectory.json and
        map.png."""
        self._drain(executor)
        self.bag.close()
        self._write_index()
        trajectory = self._trajectory()
        (self.out_dir / 'trajectory.json').write_text(json.dumps(trajectory) + '\n')
        if self.latest_map is None:
            return
        info = self.latest_map.info
        conf = np.asarray(self.latest_map.confidences, np.float32).reshape(
            len(self.latest_map.class_names), info.height, info.width)
        picture = draw_map(MapPicture(conf, list(self.latest_map.class_names), trajectory,
                                      list(result.get('waypoints', [])), self._occupancy(),
                                      title_lines(result)))
        cv2.imwrite(str(self.out_dir / 'map.png'), picture)

    def _drain(self, executor: Any, quiet_s: float = 0.3, minimum_s: float = 1.0,
               maximum_s: float = 10.0) -> None:
        """Spin until nothing new has arrived for ``quiet_s`` (one callback per spin_once, and
        the bag adds one per topic and step: a fixed number of spins would cut frames off)."""
        def progress() -> tuple[int, int, int]:
            return len(self.frame_stamps), len(self.states), self.bag.writer.message_count

        start = last_change = time.monotonic()
        seen = progress()
        while True:
            executor.spin_once(timeout_sec=0.05)
            now, current = time.monotonic(), progress()
            if current != seen:
                seen, last_change = current, now
            if now - start >= maximum_s or (now - start >= minimum_s
                                            and now - last_change >= quiet_s):
                return

    def _occupancy(self) -> np.ndarray | None:
        """``/map`` in map order (its rows are stored bottom-up)."""
        grid = self.latest_grid
        if grid is None:
            return None
        cells = np.asarray(grid.data, np.int8).reshape(grid.info.height, grid.info.width)
        return cells[::-1]

    def _write_index(self) -> None:
        by_stamp = {_stamp(s.header): s for s in self.states}
        lines = []
        for k, stamp in enumerate(self.frame_stamps):
            state = by_stamp.get(stamp)
            lines.append(json.dumps({
                'file': f'{k:04d}.png', 'stamp_ns': stamp,
                'step': None if state is None else int(state.step_count),
                'action': None if state is None else state.last_action,
                'success': None if state is None else bool(state.last_action_success)}))
        (self.out_dir / 'frames' / 'index.jsonl').write_text(''.join(f'{x}\n' for x in lines))

    def _trajectory(self) -> list[Pose]:
        """Agent poses in the map frame (start pose at the centre, facing up), this episode."""
        from amslam_common.map_frame import WorldPose, world_to_map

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


def replace_old_bag(folder: Path) -> Path:
    """``folder``, emptied of an earlier run's bag (ValueError if it holds anything else)."""
    if folder.exists():
        files = list(folder.iterdir())
        if any(f.is_dir() or not (f.suffix == '.mcap' or f.name == 'metadata.yaml')
               for f in files):
            raise ValueError(f'{folder} exists and is not a bag this recorder wrote')
        for f in files:
            f.unlink()
        folder.rmdir()
    return folder


def _target_of(wp: dict[str, Any]) -> str:
    """The class a planner waypoint's reason names first (``Fridge: most confident ...``)."""
    head = str(wp.get('reason', '')).split(':', 1)[0].split(' -> ')[0].strip()
    return head if head.isalpha() and wp.get('source') != 'expert' else ''


def _stamp(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)
