"""The thesis DSP code's options: its heading lines, its map sharing and its error normaliser.

The heading test holds the port to a transcription of the listing's lines in 32-bit floats
(the DSP's `float`, `atan2f`, `fmodf`), and the closed loop to what the lines do on a robot whose
firmware turn is positive clockwise.
"""

import math

import numpy as np
import pytest

from testbed.coverage.controller import CoverageController
from testbed.coverage.grid import THESIS_GRID
from testbed.coverage.maps import CoverageMap, coverage_error, footprint, SensingTrace
from testbed.coverage.monitor import CoverageMonitor
from testbed.coverage.params import ControllerParams, HeadingMode, MapSharing, SensingParams, UnicycleGains
from testbed.coverage.unicycle import dsp_heading_control, unicycle_command

F = np.float32
PI = F(math.pi)


def _listing(theta_control, dvi_dx, dvi_dy, ax, ay, theta_gain=-1.0):
    """The listing's lines (thesis appendix, coverage task), transcribed in float32."""
    theta_des_ap = PI / F(2.0) - F(math.atan2(F(dvi_dy), F(dvi_dx)))
    theta_des_cov = PI / F(2.0) - F(math.atan2(F(ay), F(ax)))
    theta_des = F(theta_des_ap + theta_des_cov)
    theta_control_temp = F(math.fmod(F(theta_control), F(2 * PI)))
    theta_des_temp = F(math.fmod(theta_des, F(2 * PI)))
    if theta_control_temp < -PI: theta_control_temp += F(2 * PI)  # noqa: E701 (as the listing)
    if theta_control_temp > PI: theta_control_temp -= F(2 * PI)  # noqa: E701
    if theta_des_temp < -PI: theta_des_temp += F(2 * PI)  # noqa: E701
    if theta_des_temp > PI: theta_des_temp -= F(2 * PI)  # noqa: E701
    angle_diff1 = F(theta_des_temp - theta_control_temp)
    if angle_diff1 > PI: angle_diff1 -= F(2 * PI)  # noqa: E701
    if angle_diff1 < -PI: angle_diff1 += F(2 * PI)  # noqa: E701
    return float(F(theta_gain) * angle_diff1)


def test_port_matches_the_listing():
    rng = np.random.default_rng(7)
    cases = [(0.0, 0.0, 0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 1.0, 0.0), (-7.5, 1.0, -1.0, 0.0, 0.0),
             (12.0, -0.3, 0.0, 0.0, 2.0)]
    cases += [tuple(rng.uniform(-10, 10, 5)) for _ in range(2000)]
    for theta, dx, dy, ax, ay in cases:
        port = dsp_heading_control(theta, dx, dy, ax, ay)
        ref = _listing(theta, dx, dy, ax, ay)
        # float32 against float64; near the +-pi wrap the two may land on opposite sides.
        assert port == pytest.approx(ref, abs=1e-4) or abs(abs(port - ref) - 2 * math.pi) < 1e-4


def test_zero_parts_add_half_pi_each():
    # atan2f(0, 0) = 0: a part with nothing to say still adds pi/2 (the thesis text's mode adds 0).
    assert dsp_heading_control(0.0, 0.0, 0.0, 0.0, 0.0) == pytest.approx(-math.pi)
    assert dsp_heading_control(0.0, -0.0, 0.0, 0.0, -0.0) == pytest.approx(-math.pi)  # numpy's -0.0 too
    assert dsp_heading_control(math.pi / 2, 0.0, 0.0, 0.0, 1.0) == pytest.approx(-(math.pi / 2 - math.pi / 2))


def test_mode_turns_towards_theta_des_with_the_clockwise_turn():
    gains = UnicycleGains(k_hat=1.0, k_c=1.0, k_omega=2.0, heading_mode="thesis_dsp")
    assert gains.heading_mode is HeadingMode.THESIS_DSP
    b_c = np.array([0.3, 0.1])
    alpha = math.atan2(b_c[1], b_c[0])
    cmd = unicycle_command(0.4, [0.0, 0.0], b_c, gains)
    # u_2 = -k_omega * utheta = k_omega * wrap(theta_des - theta), theta_des = pi - alpha.
    assert cmd.yaw_rate_radps == pytest.approx(2.0 * (math.pi - alpha - 0.4))
    assert cmd.speed_mps == pytest.approx(b_c @ [math.cos(0.4), math.sin(0.4)])  # the speed law is (T 17)
    # Closed loop on the heading alone: it settles at theta_des (stable with the listing's gain -1
    # because the DSP's turn is positive clockwise).
    theta = -2.0
    for _ in range(2000):
        theta += 0.01 * unicycle_command(theta, [0.0, 0.0], b_c, gains).yaw_rate_radps
    assert math.remainder(theta - (math.pi - alpha), 2 * math.pi) == pytest.approx(0.0, abs=1e-6)


def _controller(robot_id, sharing):
    params = ControllerParams(sensing=SensingParams(), map_sharing=sharing)
    return CoverageController(robot_id, params, THESIS_GRID)


def _covered(at_m):
    m = CoverageMap(THESIS_GRID, 40.0)
    trace = SensingTrace(THESIS_GRID, SensingParams(), at_m)
    m.add(trace.advance(at_m, 2.0))
    return m


@pytest.mark.parametrize("sharing, reaches", [("before_gradient", False), ("dsp_chain", True)])
def test_chain_sharing_passes_coverage_along_robots_in_range(sharing, reaches):
    # 0 at x = 0.5, 1 at 3.0 (2.5 m: within R-hat = 3), 2 at 5.5 (5 m from 0: out of range of 0).
    ctl = _controller(0, sharing)
    robots = {1: [3.0, 2.5], 2: [5.5, 2.5]}
    peers = {1: CoverageMap(THESIS_GRID, 40.0), 2: _covered((4.5, 2.5))}
    far = THESIS_GRID.window(4.5, 2.5, 0.2).index
    for _ in range(2):  # the chain needs two steps: (0,1) merges before (1,2) in the code's order
        ctl.step([0.5, 2.5, 0.0], 0.01, robots, {}, peers)
    assert bool(ctl.map.values[far].max() > 0) is reaches
    if reaches:
        assert ctl.last.merged == (1,)
        np.testing.assert_array_equal(peers[1].values, ctl.map.values)  # both ways


def test_chain_sharing_takes_the_gradient_before_the_merge():
    robots = {1: [1.0, 1.0]}
    grads = {}
    for sharing in ("before_gradient", "dsp_chain"):
        ctl = _controller(0, sharing)
        ctl.step([1.2, 1.0, 0.0], 0.01, robots, {}, {1: _covered((1.35, 1.0))})
        grads[sharing] = ctl.last.b_c
    alone = _controller(0, "before_gradient")
    alone.step([1.2, 1.0, 0.0], 0.01, robots, {}, {})
    np.testing.assert_array_equal(grads["dsp_chain"], alone.last.b_c)
    assert not np.allclose(grads["before_gradient"], alone.last.b_c)


def test_map_sharing_is_checked():
    with pytest.raises(ValueError, match="map_sharing must be one of"):
        ControllerParams(map_sharing="gossip")
    assert ControllerParams(map_sharing="dsp_chain").map_sharing is MapSharing.DSP_CHAIN


def test_arena_normaliser_is_the_dsp_code_s():
    empty = np.zeros(THESIS_GRID.shape)
    # C^3 size^2 against the trapezoid over the nodes 0 .. 4.96875 m: e(0) = 4.96875^2 / 25.
    assert coverage_error(empty, THESIS_GRID, 40.0, area_m2=25.0) == pytest.approx(4.96875 ** 2 / 25.0)
    assert coverage_error(empty, THESIS_GRID, 40.0) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="area_m2 must be finite and > 0"):
        coverage_error(empty, THESIS_GRID, 40.0, area_m2=0.0)
    mon = CoverageMonitor(THESIS_GRID, 40.0, ["a"], [SensingParams()], {}, 0.5, 1.0, 3.0, 0.001,
                          error_area_m2=25.0)
    e, _, _ = mon.add(0.0, np.array([[2.5, 2.5]]), 0.0)
    assert e == pytest.approx(4.96875 ** 2 / 25.0)
