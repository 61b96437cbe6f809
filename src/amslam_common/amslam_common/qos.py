"""The QoS profiles of the graph (docs/graph.md), defined once for every node and tool.

- :data:`STEP_QOS`: per-step topics and commands (frames, agent states, exploration commands):
  reliable, a deep history so that lock-step consumers lose nothing.
- :data:`LATCHED_QOS`: the latest value of a topic (maps, the task, camera info): reliable,
  transient-local, depth 1, so a late ``ros2 topic echo`` sees it.
- :data:`STEP_LATCHED_QOS`: a per-step topic that a late reader should still see the latest of
  (the agent state: ``ros2 topic echo /amslam/agent_state --once`` answers after a reset):
  reliable, the step depth, transient-local. Volatile lock-step readers match it unchanged.
- :func:`latched_history`: transient-local with a deeper history, for a reader that must see
  every latched message of a burst (mapping_node's per-step instance tables).
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

STEP_DEPTH = 50

STEP_QOS = QoSProfile(depth=STEP_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


STEP_LATCHED_QOS = QoSProfile(depth=STEP_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)


def latched_history(depth: int = STEP_DEPTH) -> QoSProfile:
    """Reliable, transient-local, keeping the last ``depth`` messages."""
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
