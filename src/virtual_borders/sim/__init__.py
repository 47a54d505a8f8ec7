"""The simulator: the real teaching stack (marker interface on rendered camera frames, session,
controller) in a world whose ground truth is known.

Modules: ``lab`` (the built-in 6.1 m x 3.5 m lab), ``world`` (prior map, collisions), ``robot``
(differential drive), ``noise`` (odometry and localization error models), ``camera`` (rendering),
``teacher`` (the simulated person with the marker cube), ``scenario`` (scenario files),
``runner`` (``run_scenario``), ``outputs`` (the files a run writes). Nothing is imported here, so
``import virtual_borders.sim`` stays cheap.
"""
