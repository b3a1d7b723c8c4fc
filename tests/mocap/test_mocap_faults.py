"""Mocap faults and the capture→publish pipeline: latency, dropout, link fault, stall, counter."""

import numpy as np
import pytest

from testbed.mocap.camera import CameraConfig, OverheadCamera
from testbed.mocap.faults import FaultConfig, LinkFault, MocapFaults, StallWindow
from testbed.mocap.frames import MocapTransform
from testbed.mocap.packet import decode
from testbed.mocap.system import MocapSystem

EXACT = OverheadCamera(CameraConfig(pixel_noise_px=0.0, quantisation_px=0.0))


def _system(faults=FaultConfig(), n=3, seed=0):
    return MocapSystem(n_trackables=n, rng=np.random.default_rng(seed), camera=EXACT, faults=faults)


def _truth(k, n=3):
    # Robot i moves along x by 1 mm per frame, so a frame's content tells its capture index.
    return np.array([[1.0 + 0.001 * k + i * 0.5, 1.3 + i * 0.4, 0.2 + 0.1 * i] for i in range(n)])


def test_perfect_stream_counts_frames_and_converts_frames():
    sys = _system()
    for k in range(5):
        pub = sys.step(_truth(k))
        assert pub is not None and set(pub.datagrams) == {0, 1, 2}
        for rid, data in pub.datagrams.items():
            p = decode(data, n_trackables=3)
            assert (p.frame, p.receiver_id) == (k, rid)
            arena = MocapTransform().to_arena(p.poses)
            np.testing.assert_allclose(arena, _truth(k), atol=1e-5)


@pytest.mark.parametrize("latency", [1, 3])
def test_latency_in_whole_frames(latency):
    sys = _system(FaultConfig(latency_frames=latency))
    pubs = [sys.step(_truth(k)) for k in range(10)]
    assert all(p is None for p in pubs[:latency])
    for k in range(latency, 10):
        p = pubs[k]
        assert p.frame.frame == k - latency
        assert p.publish_t_s == pytest.approx(k / 100.0)
        arena = MocapTransform().to_arena(decode(p.datagrams[0]).poses)
        np.testing.assert_allclose(arena, _truth(k - latency), atol=1e-5)


def test_dropout_rates_and_determinism():
    cfg = FaultConfig(frame_dropout_prob=0.1, trackable_dropout_prob=0.2)
    a, b = _system(cfg, seed=5), _system(cfg, seed=5)
    n = 3000
    lost_frames = nan_entries = 0
    for k in range(n):
        pa, pb = a.step(_truth(0)), b.step(_truth(0))
        assert (pa is None) == (pb is None)
        if pa is None:
            lost_frames += 1
            continue
        assert pa.datagrams == pb.datagrams
        nan_entries += int(np.isnan(pa.frame.poses[:, 0]).sum())
    assert lost_frames == a.fault_state.frames_dropped
    assert lost_frames / n == pytest.approx(0.1, abs=0.02)
    assert nan_entries / (3 * (n - lost_frames)) == pytest.approx(0.2, abs=0.02)
    assert a.fault_state.trackables_dropped == nan_entries


def test_link_fault_cuts_one_robot_from_time_t():
    sys = _system(FaultConfig(link_faults=(LinkFault(robot_id=1, start_s=0.05),)))
    got = {0: [], 1: [], 2: []}
    for k in range(10):
        pub = sys.step(_truth(k))
        for rid in got:
            got[rid].append(rid in pub.datagrams)
    assert got[1] == [True] * 5 + [False] * 5
    assert all(got[0]) and all(got[2])
    assert sys.fault_state.packets_blocked == 5


def test_stall_window_silences_stream_and_frame_counter_jumps():
    sys = _system(FaultConfig(stalls=(StallWindow(0.03, 0.06),)))
    frames = []
    for k in range(10):
        pub = sys.step(_truth(k))
        frames.append(None if pub is None else pub.frame.frame)
    assert frames == [0, 1, 2, None, None, None, 6, 7, 8, 9]
    assert sys.fault_state.frames_stalled == 3


def test_out_of_view_robot_is_nan():
    sys = _system(n=2)
    truth = np.array([[2.5, 2.5, 0.1], [9.0, 2.5, 0.1]])  # robot 1 far outside the camera's view
    p = decode(sys.step(truth).datagrams[0])
    assert np.isfinite(p.poses[0]).all() and np.isnan(p.poses[1]).all()


def test_packet_loss_rate():
    faults = MocapFaults(FaultConfig(packet_loss_prob=0.25), np.random.default_rng(9))
    delivered = sum(faults.delivers(0, 0.0) for _ in range(4000))
    assert delivered / 4000 == pytest.approx(0.75, abs=0.03)
    assert faults.packets_lost == 4000 - delivered


def test_bad_fault_configs():
    with pytest.raises(ValueError, match="latency_frames"):
        FaultConfig(latency_frames=-1)
    with pytest.raises(ValueError, match="frame_dropout_prob"):
        FaultConfig(frame_dropout_prob=1.5)
    with pytest.raises(ValueError, match="end_s"):
        StallWindow(1.0, 1.0)
    with pytest.raises(ValueError, match=r"shape \(3, 3\)"):
        _system().capture(np.zeros((2, 3)))
