"""The distributed runtime: simulator, mocap and agent processes talking UDP (docs/protocol.md)."""
