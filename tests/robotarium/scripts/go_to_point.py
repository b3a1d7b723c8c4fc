"""Two robots drive to goal points and stop: the shape of the Robotarium's go-to-point example."""

import numpy as np
import rps.robotarium as robotarium
from helpers import at_positions, uni_position_controller

N = 2
initial = np.array([[-1.0, 1.0], [-0.5, 0.5], [0.0, np.pi]])
goals = np.array([[-0.2, 0.3], [-0.4, 0.6]])
r = robotarium.Robotarium(number_of_robots=N, show_figure=False, initial_conditions=initial, sim_in_real_time=True)
x = r.get_poses()
r.step()
for _ in range(600):
    x = r.get_poses()
    if at_positions(x, goals, 0.04):
        break
    r.set_velocities(np.arange(N), uni_position_controller(x, goals))
    r.step()
else:                               # the loop ran out: stop where they are
    r.get_poses()
r.set_velocities(np.arange(N), np.zeros((2, N)))
r.step()
print("final", np.round(r.get_poses(), 3).tolist())
r.debug()
