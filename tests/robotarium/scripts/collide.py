"""Two robots driven head on into each other: the checks must fail."""

import numpy as np
import rps.robotarium as robotarium

r = robotarium.Robotarium(number_of_robots=2, initial_conditions=np.array([[-0.4, 0.4], [0.0, 0.0], [0.0, np.pi]]))
for _ in range(150):
    r.get_poses()
    r.set_velocities([0, 1], np.array([[0.15, 0.15], [0.0, 0.0]]))
    r.step()
r.debug()
