"""Five robots on a cycle graph meet (the Robotarium's consensus example, with the test's own helpers)."""

import numpy as np
from helpers import si_to_uni

from rps.robotarium import Robotarium

N = 5
r = Robotarium(number_of_robots=N, show_figure=True, sim_in_real_time=False)
neighbours = {i: [(i - 1) % N, (i + 1) % N] for i in range(N)}
for _ in range(450):
    x = r.get_poses()
    p = x[:2] + 0.05 * np.vstack([np.cos(x[2]), np.sin(x[2])])
    dxi = np.zeros((2, N))
    for i in range(N):
        for j in neighbours[i]:
            dxi[:, i] += p[:, j] - p[:, i]
    # Keep a robot's body clear of its neighbours: consensus alone drives them into one point.
    for i in range(N):
        for j in range(N):
            d = p[:, i] - p[:, j]
            if i != j and np.hypot(*d) < 0.3:
                dxi[:, i] += 0.6 * d / max(np.hypot(*d), 1e-3)
    norms = np.hypot(*dxi)
    dxi *= np.minimum(1.0, 0.12 / np.maximum(norms, 1e-9))
    r.set_velocities(np.arange(N), si_to_uni(dxi, x))
    r.step()
r.axes.plot([0], [0], "r+")      # a script may draw on the Robotarium's figure
r.call_at_scripts_end()
