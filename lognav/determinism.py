"""Results that do not depend on the machine's core count.

torch splits a CPU kernel's work by its thread count, and float sums taken in another order differ
in their last bits, which training then grows: a field trained on two threads is not the field
trained on one (measured on a 4-room house: different weights from the same recording). With
two maps trained side by side one thread is slower per map (an EVAL house's field: about 180 s
against 103 s on two threads alone; alone, the mapping benchmark's 8-room field took 101.5 s on
one thread and 102.3 s on two), so work split by house runs one single-threaded process per core.
Whatever feeds a cache or a table (maps, episodes, the local planner's training and benchmarks)
runs under :func:`torch_threads`, and work split over cores runs one such process per core
(:func:`lognav.pipeline.in_processes`).
"""

from __future__ import annotations

from contextlib import contextmanager


@contextmanager
def torch_threads(n: int = 1):
    """Run the block with ``n`` torch intra-op threads, restoring the previous count after."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(int(n))
    try:
        yield
    finally:
        torch.set_num_threads(before)


__all__ = ["torch_threads"]
