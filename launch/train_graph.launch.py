"""Training over the ROS graph: N actor pairs (sim_bridge_node ⇄ policy_node in collect mode),
each in its own namespace actor<i>, feeding one train_node through /sdac/transitions; the
learner publishes new weights on /sdac/policy_weights, which every policy_node applies live.

    ros2 launch sdac_ros train_graph.launch.py actors:=4 robot:=mini_cheetah

Each pair runs in lockstep with its own sim clock: sim_bridge_node publishes <ns>/clock and the
pair's policy_node reads it (its /clock is remapped to <ns>/clock). /sdac/* and /diagnostics
are global. Arguments: actors, robot, random_init (default true: start from an untrained
actor until the first weights arrive), policy_path.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _truthy(text: str) -> bool:
    return text.strip().lower() in ('1', 'true', 'yes', 'on')


def _nodes(context):
    config = os.path.join(get_package_share_directory('sdac_ros'), 'config')
    actors = int(LaunchConfiguration('actors').perform(context))
    if actors < 1:
        raise ValueError(f'actors must be >= 1, got {actors}')
    robot = LaunchConfiguration('robot').perform(context)
    policy_path = LaunchConfiguration('policy_path').perform(context)
    random_init = _truthy(LaunchConfiguration('random_init').perform(context)) and not policy_path
    nodes = []
    for i in range(actors):
        ns = f'actor{i}'
        nodes.append(Node(
            package='sdac_ros', executable='sim_bridge_node', name='sim_bridge_node',
            namespace=ns, output='screen',
            parameters=[os.path.join(config, 'sim_bridge.yaml'), {
                'robot': robot, 'mode': 'lockstep', 'command_source': 'random', 'seed': i,
            }],
            remappings=[('/clock', 'clock')],
        ))
        nodes.append(Node(
            package='sdac_ros', executable='policy_node', name='policy_node',
            namespace=ns, output='screen',
            parameters=[os.path.join(config, 'policy_node.yaml'), {
                'robot': robot, 'use_sim_time': True, 'collect': True, 'actor_id': i,
                'seed': i, 'policy_path': policy_path, 'random_init': random_init,
                'reset_service': 'sim_bridge_node/reset',
                # lockstep: the simulator waits on this node, so a gap in /joint_states is a
                # stall of the shared CPU (an update of train_node), not a dead robot
                'watchdog_timeout': 2.0,
            }],
            remappings=[('/clock', 'clock')],
        ))
    train_params = [{'robot': robot, 'collector': 'topic'}]
    train_yaml = os.path.join(config, 'train_node.yaml')
    if os.path.isfile(train_yaml):
        train_params.insert(0, train_yaml)
    nodes.append(Node(package='sdac_ros', executable='train_node', name='train_node',
                      output='screen', parameters=train_params))
    return nodes


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('actors', default_value='2',
                              description='number of sim_bridge_node + policy_node pairs'),
        DeclareLaunchArgument('robot', default_value='mini_cheetah',
                              description='config/robots/<robot>.yaml'),
        DeclareLaunchArgument('random_init', default_value='true',
                              description='start the actors from an untrained policy'),
        DeclareLaunchArgument('policy_path', default_value='',
                              description="start the actors from this policy file instead"),
        OpaqueFunction(function=_nodes),
    ])
