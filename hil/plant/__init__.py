"""The emulated plant of the paper's Fig. 5: the 2R arm (arm_dynamics), the surface
(surface), the arm + sensor proof mass + unilateral contact with friction (contact_plant) and
the sensors' non-idealities (sensor_imperfections). Pure physics: no bus, no firmware."""
