"""ROS 2 front end: the rclpy teaching node (``vborders ros2 teach``) and the simulator bridge
(``vborders ros2 sim``), both thin adapters on ``app.service`` and ``sim.stepper``.

Message-free conversions come from ``app.rosmsg`` (shared with the ROS 1 node); only what
differs between the two message generations (sequence fields, camera_info's lower-case names,
time stamps) is in ``ros2.messages``. rclpy is imported lazily, so this package imports anywhere.
"""
