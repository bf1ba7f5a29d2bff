"""Hardware-in-the-loop plant: the two-link arm, tip force sensor and surface of the paper's Fig. 5.

Modules: arm_dynamics (2R kinematics and rigid-body dynamics), surface (circle/line geometry),
contact_plant (arm + sensor DOF + unilateral contact with friction, fixed-step integration),
sensor_imperfections (encoder/force-sensor non-idealities), scenario (TOML scenario loader).
"""
