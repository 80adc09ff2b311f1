"""Keep what one test sets for the whole process from reaching the next."""
from collections.abc import Iterator

import pytest
import torch as th


@pytest.fixture(autouse=True)
def torch_threads() -> Iterator[None]:
    """rl-zoo3's ``--num-threads`` (and a resume) set torch's thread count for the process, and torch's
    CPU results depend on it: a run in a test would otherwise differ from the same run in a subprocess."""
    threads = th.get_num_threads()
    yield
    th.set_num_threads(threads)
