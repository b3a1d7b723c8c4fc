import pytest

from testbed.sim.simulator import Simulator


@pytest.fixture
def make_sim():
    sims = []

    def factory(scn):
        sim = Simulator(scn)
        sims.append(sim)
        return sim
    yield factory
    for s in sims:
        s.close()
