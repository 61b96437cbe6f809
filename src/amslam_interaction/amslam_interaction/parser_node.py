"""ROS 2 node serving the subgoal parser and the target object parser.

Service ``/amslam/parse_instruction`` (``amslam_msgs/srv/ParseInstruction``): instruction and
next instruction in; is-navigation, subgoal type, target, container and their confidences out,
with the target parser's ranked (target, container) readings (``candidate_*``, best first).
Empty or non-text input answers ``success=false`` with a message; the node keeps serving.

Parameters: :class:`ParserParameters`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from rclpy.node import Node

from amslam_common.params import declare_parameters, param
from amslam_common.services import service_handler
from amslam_common.spin import spin_node
from amslam_interaction.parsers import load_parsers
from amslam_msgs.srv import ParseInstruction

SERVICE_NAME = '/amslam/parse_instruction'


@dataclass(frozen=True)
class ParserParameters:
    """parser_node's parameters."""

    checkpoint_dir: str = param('', 'folder of the parsers\' checkpoints ("": the ones shipped '
                                'with the package)')


class ParserNode(Node):
    """Loads both parsers once and answers ParseInstruction requests."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__('parser_node', **node_kwargs)
        self.params = declare_parameters(self, ParserParameters)
        directory = self.params.checkpoint_dir or None
        self.parser = load_parsers(directory)
        self.service = self.create_service(ParseInstruction, SERVICE_NAME, self._on_request)
        self.get_logger().info(f'parsers loaded from {directory or "shipped checkpoints"}; '
                               f'serving {SERVICE_NAME}')

    @service_handler
    def _on_request(self, request: ParseInstruction.Request,
                    response: ParseInstruction.Response) -> ParseInstruction.Response:
        try:
            result = self.parser.parse(request.instruction, request.next_instruction)
        except ValueError as err:
            response.success = False
            response.message = str(err)
            return response
        response.success = True
        response.message = ''
        response.is_navigation = result.is_navigation
        response.navigation_confidence = float(result.navigation_confidence)
        response.subgoal_type = result.subgoal_type
        response.subgoal_type_confidence = float(result.subgoal_type_confidence)
        response.target = result.target
        response.target_confidence = float(result.target_confidence)
        response.container = result.container
        response.container_confidence = float(result.container_confidence)
        response.candidate_targets = [c.target for c in result.candidates]
        response.candidate_containers = [c.container for c in result.candidates]
        response.candidate_probabilities = [float(c.probability) for c in result.candidates]
        return response


def main(args: list[str] | None = None) -> None:
    spin_node(ParserNode, args)


if __name__ == '__main__':
    main()
