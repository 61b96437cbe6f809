"""ROS 2 node serving the subgoal parser, the target object parser and the task reader.

Service ``/amslam/parse_instruction`` (``amslam_msgs/srv/ParseInstruction``): instruction and
next instruction in; is-navigation, subgoal type, target, container and their confidences out,
with the target parser's ranked (target, container) readings (``candidate_*``, best first).
Empty or non-text input answers ``success=false`` with a message; the node keeps serving.

Service ``/amslam/parse_task`` (``amslam_msgs/srv/ParseTask``): a task's goal text and every
instruction in; one consistent reading of the whole task out (the task reader over the same
parsers, docs/task_reader.md): its subgoals with targets, containers and receptacles, and the
next readings of each navigation. Bad input answers ``success=false`` with ``BAD_REQUEST``.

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
from amslam_interaction.task_reader import TaskReaderCheckpointError, load_task_reader
from amslam_msgs.msg import Subgoal as SubgoalMsg
from amslam_msgs.srv import ParseInstruction, ParseTask

SERVICE_NAME = '/amslam/parse_instruction'
TASK_SERVICE_NAME = '/amslam/parse_task'


@dataclass(frozen=True)
class ParserParameters:
    """parser_node's parameters."""

    checkpoint_dir: str = param('', 'folder of the parsers\' checkpoints ("": the ones shipped '
                                'with the package)')
    task_reader_dir: str = param('', 'folder of the task reader\'s checkpoint ("": the one '
                                 'shipped with the package)')


class ParserNode(Node):
    """Loads both parsers once and answers ParseInstruction requests."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__('parser_node', **node_kwargs)
        self.params = declare_parameters(self, ParserParameters)
        directory = self.params.checkpoint_dir or None
        self.parser = load_parsers(directory)
        self.reader, self.reader_error = None, ''
        try:
            self.reader = load_task_reader(self.params.task_reader_dir or None, self.parser)
        except TaskReaderCheckpointError as err:  # parse_instruction still serves
            self.reader_error = str(err)
            self.get_logger().error(f'no task reader: {err}')
        # the services appear once everything is loaded: a caller that sees them gets answers
        self.service = self.create_service(ParseInstruction, SERVICE_NAME, self._on_request)
        self.task_service = self.create_service(ParseTask, TASK_SERVICE_NAME, self._on_task)
        self.get_logger().info(f'parsers loaded from {directory or "shipped checkpoints"}; '
                               f'serving {SERVICE_NAME} and {TASK_SERVICE_NAME}')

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


    @service_handler
    def _on_task(self, request: ParseTask.Request,
                 response: ParseTask.Response) -> ParseTask.Response:
        if self.reader is None:
            response.success, response.error_code = False, ParseTask.Response.INTERNAL
            response.message = f'the task reader is not loaded: {self.reader_error}'
            return response
        try:
            reading = self.reader.read(request.goal_text, list(request.instructions))
        except ValueError as err:
            response.success, response.error_code = False, ParseTask.Response.BAD_REQUEST
            response.message = str(err)
            return response
        response.success, response.message, response.error_code = True, '', ''
        response.task_type = reading.task_type
        response.task_type_confidence = float(reading.task_type_probability)
        response.reading_confidence = float(reading.probability)
        response.fallback = bool(reading.fallback)
        response.subgoals = [
            SubgoalMsg(index=i, type=sg.type, target=sg.target, container=sg.container,
                       receptacle=sg.receptacle, instruction=str(text), source='task')
            for i, (sg, text) in enumerate(zip(reading.subgoals, request.instructions,
                                               strict=True))]
        alternatives = [(i, t, c) for i, sg in enumerate(reading.subgoals)
                        for t, c in sg.alternatives]
        response.alternative_subgoal = [a[0] for a in alternatives]
        response.alternative_targets = [a[1] for a in alternatives]
        response.alternative_containers = [a[2] for a in alternatives]
        return response


def main(args: list[str] | None = None) -> None:
    spin_node(ParserNode, args)


if __name__ == '__main__':
    main()
