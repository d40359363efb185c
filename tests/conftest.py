"""Shared test set-up for the engine tests.

OMP_WAIT_POLICY=PASSIVE: with the default (spinning) policy, OpenMP threads
on an oversubscribed machine (a shared CI runner, other jobs on the cores)
make every short parallel region wait for a descheduled spinner; FIRE on 400
disks went from 0.03 s to 10 s that way. Results do not depend on it.
It must be set before the OpenMP runtime loads, i.e. before pykolm is
imported, which is why it lives here.
"""
import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import pytest  # noqa: E402


@pytest.fixture
def restore_threads():
    """Restores pykolm's OpenMP thread count after the test."""
    import pykolm
    n = pykolm.get_num_threads()
    yield n
    pykolm.set_num_threads(n)
