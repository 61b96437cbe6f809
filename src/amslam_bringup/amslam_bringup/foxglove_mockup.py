"""A picture of the Foxglove layout docs/foxglove.md describes, drawn from an episode's bag.

    python -m amslam_bringup.foxglove_mockup RECORD_DIR/bag [--result RESULT.json]
        [--step N] --out docs/img/foxglove_panels.png

Four panels as the bridge feeds them, from the bag's real messages at step N (default: the
last): Image ``/camera/image_raw``, Image ``/amslam/semantic_map/image`` (the bridge's own
drawing, with the result's waypoints), a top view of what the 3D panel shows (``/map`` with the
trajectory and the waypoints) and Raw Messages ``/amslam/agent_state``. A mock-up for the
docs, not a screenshot: Foxglove's own chrome is left out.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from rclpy.serialization import deserialize_message

from amslam_bringup import foxglove_views as views
from amslam_bringup.recorder import CELL_PX, MARGIN_PX, MapPicture, draw_map
from amslam_ros2cli.interfaces import import_type
from amslam_ros2cli.rosbag2.reader import BagReader
from amslam_ros2cli.yaml_format import to_yaml

PANEL_W, PANEL_H, TITLE_H = 640, 520, 28
BACKGROUND, TITLE_BG, TEXT = (24, 24, 28), (45, 45, 52), (225, 225, 230)   # BGR
TOPICS = ('/camera/image_raw', '/amslam/semantic_map', '/map', '/amslam/agent_state',
          '/amslam/task')


def latest_messages(bag: Path, step: int | None) -> tuple[dict[str, Any], views.EpisodeTrack]:
    """The last message of each topic up to the agent state of ``step``, and the track."""
    latest: dict[str, Any] = {}
    track = views.EpisodeTrack()
    for message in BagReader(bag).messages(list(TOPICS)):
        msg = deserialize_message(message.data, import_type(message.type))
        if message.topic == '/amslam/agent_state':
            if step is not None and msg.step_count > step and track.start is not None:
                break
            track.add_state(msg.step_count, msg.x, msg.y, msg.rotation)
        latest[message.topic] = msg
    return latest, track


def _fit(image: np.ndarray, width: int, height: int) -> np.ndarray:
    scale = min(width / image.shape[1], height / image.shape[0])
    size = (int(image.shape[1] * scale), int(image.shape[0] * scale))
    resized = cv2.resize(image, size, interpolation=cv2.INTER_NEAREST if scale > 1
                         else cv2.INTER_AREA)
    canvas = np.full((height, width, 3), BACKGROUND, np.uint8)
    y, x = (height - size[1]) // 2, (width - size[0]) // 2
    canvas[y:y + size[1], x:x + size[0]] = resized
    return canvas


def _panel(title: str, body: np.ndarray) -> np.ndarray:
    panel = np.full((PANEL_H, PANEL_W, 3), BACKGROUND, np.uint8)
    panel[:TITLE_H] = TITLE_BG
    cv2.putText(panel, title, (10, 19), cv2.FONT_HERSHEY_SIMPLEX, 0.5, TEXT, 1, cv2.LINE_AA)
    panel[TITLE_H:] = _fit(body, PANEL_W, PANEL_H - TITLE_H)
    cv2.rectangle(panel, (0, 0), (PANEL_W - 1, PANEL_H - 1), (70, 70, 80), 1)
    return panel


def _text(lines: list[str]) -> np.ndarray:
    body = np.full((PANEL_H - TITLE_H, PANEL_W, 3), BACKGROUND, np.uint8)
    for k, line in enumerate(lines[:27]):
        cv2.putText(body, line[:78], (12, 22 + 18 * k), cv2.FONT_HERSHEY_PLAIN, 1.0, TEXT, 1,
                    cv2.LINE_AA)
    return body


def _top_view(grid: np.ndarray, track: views.EpisodeTrack) -> np.ndarray:
    """/map cells (free light, blocked dark, unknown black) with the path and the waypoints."""
    no_objects = np.zeros((2, *grid.shape), np.float32)       # one empty class + navigable
    picture = draw_map(MapPicture(no_objects, ['-', 'Navigable'], track.map_poses(),
                                  list(track.waypoints), grid))
    return picture[:, :MARGIN_PX * 2 + grid.shape[1] * CELL_PX]     # the map, no legend


def mockup(bag: Path, result: dict[str, Any] | None, step: int | None) -> np.ndarray:
    latest, track = latest_messages(bag, step)
    for wp in (result or {}).get('waypoints', []):
        track.add_waypoint(wp['row'], wp['col'], wp['rotation'], wp.get('horizon', -1000),
                           wp.get('source', ''), wp.get('reason', ''))
    image, smap, grid_msg, state = (latest[t] for t in TOPICS[:4])
    camera = np.frombuffer(bytes(image.data), np.uint8).reshape(image.height, image.width, 3)
    conf = views.semantic_confidences(list(smap.class_names), smap.info.height,
                                      smap.info.width, smap.confidences)
    grid = views.occupancy_in_map_order(grid_msg.info.height, grid_msg.info.width,
                                        grid_msg.data)
    task = latest.get('/amslam/task')
    title = [] if task is None else [f'{task.split}/{task.index}  {task.task_type}',
                                     task.goal_text]
    picture = views.map_picture(conf, list(smap.class_names), grid, track,
                                [*title, f'step {state.step_count}: {state.last_action}'])
    panels = [
        _panel('Image  /camera/image_raw', cv2.cvtColor(camera, cv2.COLOR_RGB2BGR)),
        _panel('Image  /amslam/semantic_map/image', cv2.cvtColor(picture, cv2.COLOR_RGB2BGR)),
        _panel('3D  /map  /tf  /amslam/trajectory  /amslam/waypoints (top view)',
               _top_view(grid, track)),
        _panel('Raw Messages  /amslam/agent_state', _text(to_yaml(state).splitlines())),
    ]
    return np.vstack([np.hstack(panels[:2]), np.hstack(panels[2:])])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('bag', type=Path)
    parser.add_argument('--result', type=Path, default=None, help="the episode's --json")
    parser.add_argument('--step', type=int, default=None)
    parser.add_argument('--out', type=Path, required=True)
    args = parser.parse_args(argv)
    result = json.loads(args.result.read_text()) if args.result else None
    picture = mockup(args.bag, result, args.step)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(args.out), picture, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    print(f'{args.out}: {picture.shape[1]}x{picture.shape[0]}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
