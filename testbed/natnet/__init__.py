"""NatNet, OptiTrack Motive's streaming protocol (docs/protocol.md section 8): the codec, what the
simulated mocap streams and its server, and the bridge from a real stream to the thesis packets."""
