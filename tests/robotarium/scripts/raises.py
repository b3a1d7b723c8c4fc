"""A script that fails part way: its run must still be written, marked as failed."""

import numpy as np
from rps.robotarium import Robotarium

r = Robotarium(number_of_robots=1, initial_conditions=np.array([[0.0], [0.0], [0.0]]))
for k in range(40):
    r.get_poses()
    r.set_velocities([0], np.array([[0.1], [0.0]]))
    r.step()
raise RuntimeError("the script's own bug at iteration 40")
