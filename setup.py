"""sdac_ros: an ament_python package that also installs with plain pip."""
import os
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'sdac_ros'


def tree(folder):
    """data_files entries that install `folder` under share/sdac_ros, keeping its layout."""
    entries = {}
    for path in glob(os.path.join(folder, '**', '*'), recursive=True):
        if os.path.isfile(path) and '__pycache__' not in path:
            target = os.path.join('share', PACKAGE, os.path.dirname(path))
            entries.setdefault(target, []).append(path)
    return sorted(entries.items())


setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench', 'bench.*']),
    package_data={'sim_bridge': ['models/*.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        *tree('config'),
        *tree('launch'),
        *tree('policies'),
    ],
    python_requires='>=3.10',
    install_requires=[
        # torch: the upper bound keeps pip on the CPU wheel this project is tested with;
        # an open range makes pip fetch a multi-GB CUDA build.
        'torch>=2.2,<=2.13.0',
        'numpy>=1.24,<3',
        # mujoco: the shipped policies' evaluation tables (policies/*.md) were made with 4.0.x;
        # 4.1.0 shifts them (Cassie RMS v_x 0.420 -> 0.421, contact timing 0.1704 -> 0.1633).
        # Widen after re-evaluating the cards (sdac-eval --robot R).
        'mujoco>=4.0.1,<4.1',
        'pin>=3.0,<5',
        'osqp>=1.0,<2',
        'safetensors>=0.4,<1',
        'PyYAML>=6,<7',
        'rosbags>=0.10,<1',
        'matplotlib>=3.7,<4',
        # rclpy and the standard messages, unless a system ROS 2 Jazzy provides them.
        'ros-jazzy-rclpy[fastrtps]>=7.1,<8; python_version=="3.11"',
        'ros-jazzy-common-interfaces>=5.3,<6; python_version=="3.11"',
    ],
    extras_require={
        'test': ['pytest>=8', 'scipy>=1.10', 'colcon-core>=0.15', 'colcon-ros>=0.5'],
        'export': ['onnx>=1.15'],
    },
    zip_safe=False,
    maintainer='sdac_ros maintainers',
    maintainer_email='maintainers@sdac-ros.dev',
    description='SDAC safe distributional RL locomotion controller for ROS 2 Jazzy',
    license='MIT',
    entry_points={
        'console_scripts': [
            'sim_bridge_node = sim_bridge.node:main',
            'policy_node = sdac_ros.nodes.policy_node:main',
            'train_node = sdac_ros.nodes.train_node:main',
            'record_node = sdac_ros.nodes.record_node:main',
            'analyze = sdac_ros.nodes.analyze:main',
            'sdac-eval = sdac_ros.training.evaluate:main',
            'sdac-train = sdac_ros.training.cli:main',
            'sdac-export = sdac_ros.training.export:main',
            'sdac-video = sdac_ros.training.video:main',
            'sdac-ship = sdac_ros.training.ship:main',
            'sdac-carry = sdac_ros.training.carry:main',
        ],
    },
)
