"""A script that never calls debug(): it still gets its report and metrics.json at exit."""

import numpy as np
from rps.robotarium import Robotarium

r = Robotarium(number_of_robots=1, initial_conditions=np.array([[0.0], [0.0], [1.0]]))
for k in range(30):
    r.get_poses()
    r.set_velocities([0], np.array([[0.05], [0.5]]))
    r.step()
