"""sim_bridge_node + policy_node for one robot, with the parameter files in config/.

    ros2 launch sdac_ros sim.launch.py robot:=mini_cheetah mode:=lockstep viewer:=false
    ros2 topic pub /cmd_vel geometry_msgs/msg/Twist "{linear: {x: 1.0}}"

Arguments: robot, mode (lockstep | realtime), command_source (topic | random), viewer,
policy_path ('' = policies/<robot>.safetensors), random_init (untrained actor).
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def generate_launch_description():
    config = os.path.join(get_package_share_directory('sdac_ros'), 'config')
    args = [
        DeclareLaunchArgument('robot', default_value='mini_cheetah',
                              description='config/robots/<robot>.yaml'),
        DeclareLaunchArgument('mode', default_value='lockstep',
                              description='lockstep | realtime'),
        DeclareLaunchArgument('command_source', default_value='topic',
                              description='topic (/cmd_vel from the user) | random'),
        DeclareLaunchArgument('viewer', default_value='false',
                              description='open the MuJoCo viewer'),
        DeclareLaunchArgument('policy_path', default_value='',
                              description="policy file; '' = policies/<robot>.safetensors"),
        DeclareLaunchArgument('random_init', default_value='false',
                              description='untrained actor (no policy file needed)'),
    ]
    robot = LaunchConfiguration('robot')
    sim = Node(
        package='sdac_ros', executable='sim_bridge_node', name='sim_bridge_node',
        output='screen',
        parameters=[os.path.join(config, 'sim_bridge.yaml'), {
            'robot': robot,
            'mode': LaunchConfiguration('mode'),
            'command_source': LaunchConfiguration('command_source'),
            'viewer': ParameterValue(LaunchConfiguration('viewer'), value_type=bool),
        }],
    )
    policy = Node(
        package='sdac_ros', executable='policy_node', name='policy_node', output='screen',
        parameters=[os.path.join(config, 'policy_node.yaml'), {
            'robot': robot,
            'use_sim_time': True,
            'policy_path': ParameterValue(LaunchConfiguration('policy_path'), value_type=str),
            'random_init': ParameterValue(LaunchConfiguration('random_init'), value_type=bool),
        }],
    )
    return LaunchDescription([*args, sim, policy])
