"""Controller plug-ins: pure objects, estimates and time in, (v, ω) command out.

They know nothing of sockets or PyBullet; the agent process calls ``compute`` each control tick.
"""
