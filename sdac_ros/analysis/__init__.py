"""Analysis of recorded runs and training logs (no rclpy): rosbag2 I/O with rosbags, time
series of one robot, metrics recomputed with the task code, PNG plots, summary tables.

Used by the `analyze` console script (a bag directory or a training log) and by record_node
(`bag.BagWriter`).
"""
from sdac_ros.analysis.bag import BagWriter, bag_topics, message_definition, read_topics
from sdac_ros.analysis.metrics import (RunMetrics, gait_contacts, run_costs, run_metrics,
                                       summary_table, training_summary)
from sdac_ros.analysis.series import RunSeries, build_series, detect_robot

__all__ = ['BagWriter', 'bag_topics', 'message_definition', 'read_topics', 'RunMetrics',
           'gait_contacts', 'run_costs', 'run_metrics', 'summary_table', 'training_summary',
           'RunSeries', 'build_series', 'detect_robot']
