"""Bags without rclpy: rosbag2 directories of MCAP files, and sqlite3 ones to read (mcap +
rosbags only).

API index:

- :class:`~vbi_ros.bag.writer.BagWriter`: create a bag, register topics (schema with the
  full ros2msg definition, offered QoS, type hash), append CDR messages, flush, close
  (summary, ``rosbag2`` metadata record, ``metadata.yaml`` version 9); chunk compression,
  and splitting into ``<bag>_N.mcap`` files by size or duration.
- :class:`~vbi_ros.bag.reader.BagReader`: open a bag directory (MCAP, one file or split;
  sqlite3) or an ``.mcap`` or ``.db3`` file, read its topics and messages in log-time order;
  salvages a file whose writer was killed.
- :func:`~vbi_ros.bag.recover.reindex`: copy a damaged bag into a new, complete one.
- :func:`~vbi_ros.bag.identify.identify`: the online estimator over a bag's IMU and odometry.
- :mod:`~vbi_ros.bag.definitions`: full message definitions and RIHS01 hashes.
- :mod:`~vbi_ros.bag.qos`: offered QoS profiles in rosbag2's version 9 form.
- :mod:`~vbi_ros.bag.frames`: the car's ``/tf_static`` (tf2_msgs via rosbags).
- :mod:`~vbi_ros.bag.errors`: :class:`BagError` and its kin (``SimCoreError`` subclasses, so
  the ``vbi`` command reports them as one line, exit status 2).
"""

from __future__ import annotations

from vbi_ros.bag.errors import BagError, BagWriteError, DefinitionError
from vbi_ros.bag.reader import BagReader, RawMessage, TopicInfo
from vbi_ros.bag.recover import ReindexResult, reindex
from vbi_ros.bag.writer import BagWriter

__all__ = [
    "BagError",
    "BagReader",
    "BagWriteError",
    "BagWriter",
    "DefinitionError",
    "RawMessage",
    "ReindexResult",
    "TopicInfo",
    "reindex",
]
