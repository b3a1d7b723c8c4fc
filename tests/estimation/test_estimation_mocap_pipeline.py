"""End to end without sockets: camera → faults → packet bytes → decode → frame transform → estimator.

A driven robot is tracked through the default overhead camera; from t = 8 s its mocap link breaks
(the thesis's Experiment 5) and the agent must halt 500 ms later.
"""

import math

import numpy as np

from testbed.estimation.fusion import AgentEstimator, FusionConfig
from testbed.estimation.odometry import COUNTS_PER_M_THESIS
from testbed.mocap.faults import FaultConfig, LinkFault
from testbed.mocap.packet import decode
from testbed.mocap.system import MocapSystem


def test_tracking_through_mocap_bytes_then_link_fault_halts():
    rng = np.random.default_rng(17)
    mocap = MocapSystem(
        n_trackables=2, rng=np.random.default_rng(18),
        faults=FaultConfig(latency_frames=1, trackable_dropout_prob=0.05, link_faults=(LinkFault(0, 8.0),)),
    )
    est = AgentEstimator(FusionConfig(settle_s=2.0))
    x, y, th = 1.2, 3.1, -2.0
    left = right = 0.0
    other = np.array([4.0, 4.0, 0.5])
    dt, bias, track = 0.001, 0.03, 0.3
    halted_at = None
    errors = []
    for k in range(9000):
        t = k * dt
        v, w = (0.0, 0.0) if est.calibrating else (0.2, 0.3 * math.sin(0.5 * t))
        left += (v - w * track / 2) * dt * COUNTS_PER_M_THESIS
        right += (v + w * track / 2) * dt * COUNTS_PER_M_THESIS
        x += v * math.cos(th) * dt
        y += v * math.sin(th) * dt
        th += w * dt
        est.add_odometry(t + dt, math.floor(left), math.floor(right), w + bias + rng.normal(0, 0.005))
        if k % 10 == 9:
            pub = mocap.step(np.array([[x, y, th], other]))
            if pub is not None and 0 in pub.datagrams:
                packet = decode(pub.datagrams[0], n_trackables=2)
                own = packet.own_pose()
                est.add_mocap(t + dt, None if own is None else mocap.transform.to_arena(own))
        if 3.0 < t < 8.0:
            errors.append(math.hypot(est.state[0] - x, est.state[1] - y))
        if halted_at is None and t > 2.5 and est.should_halt(t + dt):
            halted_at = t + dt
    assert est.updates > 400 and est.yaw_rejections == 0
    assert est.mocap_unusable > 0  # the 5 % trackable dropout reached the agent as NaN entries
    # The filter trusts dead reckoning (Q << R) so it lags the 10 ms-late camera a little.
    assert np.mean(errors) < 0.01, np.mean(errors)
    # Last packet published at 7.99 s; halt once it is more than 0.5 s old.
    assert halted_at is not None and 8.49 < halted_at < 8.52
    assert mocap.fault_state.packets_blocked == 100
