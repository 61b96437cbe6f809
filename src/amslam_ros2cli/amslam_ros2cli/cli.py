"""The ros2 command: ros2cli's syntax and output shapes, on rclpy's graph API.

ros2cli is not installable from PyPI, so amslam ships this subset:
run, topic (list, echo, hz, info), node (list, info), service (list, type, call),
param (list, get, set, describe, dump), bag (record, info, play; rosbag2's MCAP storage),
interface (show, package).
"""

from __future__ import annotations

import argparse
import sys

_VERBS = {
    'run': 'Run a package specific executable',
    'topic': 'Various topic related sub-commands',
    'node': 'Various node related sub-commands',
    'service': 'Various service related sub-commands',
    'interface': 'Show information about ROS interfaces',
    'param': 'Various param related sub-commands',
    'bag': 'Various rosbag related sub-commands',
}


class _Parser(argparse.ArgumentParser):
    """argparse that exits with ros2cli's usage error code (2) and message shape."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        print(f'{self.prog}: error: {message}', file=sys.stderr)
        raise SystemExit(2)


def _add_timeout(parser: argparse.ArgumentParser, default: float) -> None:
    parser.add_argument('--timeout', type=float, default=default,
                        help=f'seconds to wait for the graph (default {default})')


def _topic_parser(verbs: argparse._SubParsersAction) -> None:
    topic = verbs.add_parser('topic', help=_VERBS['topic'])
    sub = topic.add_subparsers(dest='sub', metavar='Commands', required=True)
    listing = sub.add_parser('list', help='Output a list of available topics')
    listing.add_argument('-t', '--show-types', action='store_true')
    echo = sub.add_parser('echo', help='Output messages from a topic')
    echo.add_argument('topic_name')
    echo.add_argument('message_type', nargs='?', help='ignored: the type is taken from the graph')
    echo.add_argument('--once', action='store_true', help='print the first message and exit')
    echo.add_argument('--field', help='print one field, for example header.stamp')
    echo.add_argument('--no-arr', action='store_true', help="don't print array fields")
    echo.add_argument('--truncate-length', type=int, default=128,
                      help='abbreviate arrays and strings longer than this (-1: never)')
    _add_timeout(echo, 5.0)
    hz = sub.add_parser('hz', help='Print the average publishing rate to screen')
    hz.add_argument('topic_name')
    hz.add_argument('--window', '-w', type=int, default=10000)
    hz.add_argument('--duration', type=float, default=None, help='stop after this many seconds')
    _add_timeout(hz, 5.0)
    info = sub.add_parser('info', help='Print information about a topic')
    info.add_argument('topic_name')
    info.add_argument('-v', '--verbose', action='store_true')
    _add_timeout(info, 2.0)


def _other_parsers(verbs: argparse._SubParsersAction) -> None:
    run = verbs.add_parser('run', help=_VERBS['run'])
    run.add_argument('package_name')
    run.add_argument('executable_name')
    run.add_argument('argv', nargs=argparse.REMAINDER)
    node = verbs.add_parser('node', help=_VERBS['node'])
    node_sub = node.add_subparsers(dest='sub', metavar='Commands', required=True)
    node_list = node_sub.add_parser('list', help='Output a list of available nodes')
    node_list.add_argument('-c', '--count-nodes', action='store_true')
    node_info = node_sub.add_parser('info', help='Output information about a node')
    node_info.add_argument('node_name')
    service = verbs.add_parser('service', help=_VERBS['service'])
    srv_sub = service.add_subparsers(dest='sub', metavar='Commands', required=True)
    srv_list = srv_sub.add_parser('list', help='Output a list of available services')
    srv_list.add_argument('-t', '--show-types', action='store_true')
    srv_type = srv_sub.add_parser('type', help='Output a service type')
    srv_type.add_argument('service_name')
    srv_call = srv_sub.add_parser('call', help='Call a service')
    srv_call.add_argument('service_name')
    srv_call.add_argument('service_type')
    srv_call.add_argument('values', nargs='?', default='{}')
    srv_call.add_argument('-r', '--rate', type=float, default=None)
    srv_call.add_argument('--timeout', type=float, default=None, metavar='SECONDS',
                          help='give up when the service is not there, or has not answered a '
                               'request, after this many seconds (default: wait as long as it '
                               'takes, as ros2cli does)')
    interface = verbs.add_parser('interface', help=_VERBS['interface'])
    if_sub = interface.add_subparsers(dest='sub', metavar='Commands', required=True)
    if_show = if_sub.add_parser('show', help='Output the interface definition')
    if_show.add_argument('type')
    if_show.add_argument('--all-comments', action='store_true')
    if_pkg = if_sub.add_parser('package', help='Output a list of interfaces of a package')
    if_pkg.add_argument('package_name')


def _param_parser(verbs: argparse._SubParsersAction) -> None:
    param = verbs.add_parser('param', help=_VERBS['param'])
    sub = param.add_subparsers(dest='sub', metavar='Commands', required=True)
    listing = sub.add_parser('list', help='Output a list of available parameters')
    listing.add_argument('node_name', nargs='?', help='Name of the ROS node (default: all)')
    listing.add_argument('--param-type', action='store_true',
                         help='Print parameter types with parameter names')
    listing.add_argument('--filter', default=None, help='only names matching this regex')
    _add_timeout(listing, 5.0)
    get = sub.add_parser('get', help='Get parameter')
    get.add_argument('node_name')
    get.add_argument('parameter_name')
    get.add_argument('--hide-type', action='store_true', help='Hide the type information')
    _add_timeout(get, 5.0)
    setter = sub.add_parser('set', help='Set parameter')
    setter.add_argument('node_name')
    setter.add_argument('parameter_name')
    setter.add_argument('value', help='parsed as YAML: true, 3, 0.5, [1, 2], text')
    _add_timeout(setter, 5.0)
    describe = sub.add_parser('describe', help='Show descriptive information about parameters')
    describe.add_argument('node_name')
    describe.add_argument('parameter_names', nargs='+')
    _add_timeout(describe, 5.0)
    dump = sub.add_parser('dump', help='Print the parameters of a node as a YAML file')
    dump.add_argument('node_name')
    _add_timeout(dump, 5.0)


def _bag_parser(verbs: argparse._SubParsersAction) -> None:
    bag = verbs.add_parser('bag', help=_VERBS['bag'])
    sub = bag.add_subparsers(dest='sub', metavar='Commands', required=True)
    record = sub.add_parser('record', help='Record ROS data to a bag (MCAP storage)')
    record.add_argument('topics', nargs='*', help='topics to record')
    record.add_argument('-a', '--all', action='store_true', help='record every topic')
    record.add_argument('-o', '--output', default=None,
                        help='bag folder to create (default rosbag2_YYYY_MM_DD-HH_MM_SS)')
    record.add_argument('-s', '--storage', default='mcap', choices=['mcap'])
    record.add_argument('--max-duration', type=float, default=None, metavar='SECONDS',
                        help='stop recording after this many seconds (default: at Ctrl-C)')
    info = sub.add_parser('info', help='Print information about a bag to the screen')
    info.add_argument('bag_path')
    play = sub.add_parser('play', help='Play back ROS data from a bag')
    play.add_argument('bag_path')
    play.add_argument('-r', '--rate', type=float, default=1.0, help='playback speed factor')
    play.add_argument('--topics', nargs='+', default=None, help='play only these topics')
    play.add_argument('--delay', type=float, default=None, metavar='SECONDS',
                      help='wait this long before playing (default: until discovery settles)')


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog='ros2', description='ros2 is an extensible command-line tool for ROS 2.')
    verbs = parser.add_subparsers(dest='verb', metavar='Commands', required=True,
                                  parser_class=_Parser)
    _topic_parser(verbs)
    _other_parsers(verbs)
    _param_parser(verbs)
    _bag_parser(verbs)
    return parser


def _dispatch(args: argparse.Namespace) -> int:
    from amslam_ros2cli.verbs import interface, node, param, run, service, topic

    table = {
        ('run', None): lambda: run.main(args.package_name, args.executable_name, args.argv),
        ('topic', 'list'): lambda: topic.list_topics(args.show_types),
        ('topic', 'echo'): lambda: topic.echo(args.topic_name, args.once, args.field, args.no_arr,
                                              args.truncate_length, args.timeout),
        ('topic', 'hz'): lambda: topic.hz(args.topic_name, args.window, args.duration,
                                          args.timeout),
        ('topic', 'info'): lambda: topic.info(args.topic_name, args.verbose, args.timeout),
        ('node', 'list'): lambda: node.list_nodes(args.count_nodes),
        ('node', 'info'): lambda: node.info(args.node_name),
        ('service', 'list'): lambda: service.list_services(args.show_types),
        ('service', 'type'): lambda: service.service_type(args.service_name),
        ('service', 'call'): lambda: service.call(args.service_name, args.service_type,
                                                  args.values, args.rate, args.timeout),
        ('interface', 'show'): lambda: interface.show_type(args.type, args.all_comments),
        ('interface', 'package'): lambda: interface.list_package(args.package_name),
        ('param', 'list'): lambda: param.list_params(args.node_name, args.param_type,
                                                     args.filter, args.timeout),
        ('param', 'get'): lambda: param.get(args.node_name, args.parameter_name,
                                            args.hide_type, args.timeout),
        ('param', 'set'): lambda: param.set_param(args.node_name, args.parameter_name,
                                                  args.value, args.timeout),
        ('param', 'describe'): lambda: param.describe(args.node_name, args.parameter_names,
                                                      args.timeout),
        ('param', 'dump'): lambda: param.dump(args.node_name, args.timeout),
    }
    if args.verb == 'bag':
        return _bag(args)
    return table[(args.verb, getattr(args, 'sub', None))]()


def _bag(args: argparse.Namespace) -> int:
    from amslam_ros2cli.verbs import bag

    if args.sub == 'record':
        return bag.record(args.topics, args.all, args.output, args.max_duration)
    if args.sub == 'info':
        return bag.info(args.bag_path)
    return bag.play(args.bag_path, args.rate, args.topics, args.delay)


def _shutdown_error() -> type[BaseException]:
    """rclpy's ExternalShutdownException (SIGTERM/SIGINT seen by rclpy's own handler)."""
    from rclpy.executors import ExternalShutdownException

    return ExternalShutdownException


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return _dispatch(args)
    except KeyboardInterrupt:
        return 130
    except _shutdown_error():  # evaluated only when something is raised
        return 130


if __name__ == '__main__':
    sys.exit(main())
