"""ROS 2 recordings in and out (the ``ros`` extra: rosbags, with mcap-ros2-support as the independent reader).

``agrilogic bag info|plan`` (:mod:`agrilogic.ros.cli`), the per-frame function a live node would call
(:func:`agrilogic.ros.pipeline.plan_frame`) and the simulated trial as a recording
(:mod:`agrilogic.ros.sim_bag`, ``agrilogic sim run --bag``). docs/ros.md describes topics and frames.
"""
