"""A robot driven straight out of the arena: the walls stop it, and the checks must fail."""

import numpy as np
from rps.robotarium import Robotarium

r = Robotarium(number_of_robots=1, initial_conditions=np.array([[1.2], [0.0], [0.0]]))
for _ in range(120):
    r.get_poses()
    r.set_velocities([0], np.array([[0.15], [0.0]]))
    r.step()
r.debug()
