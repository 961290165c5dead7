"""BLAS threads for the library's small-matrix work: one thread unless asked for more.

    with blas_threads():          # HRL_THREADS threads, or 1 when it is unset
        trainer.train(20_000)

    @limit_threads                # the same around every call of a function
    def train_rbm(...): ...

Every product in this library is small (a few to a few hundred rows), so a second BLAS thread
has almost nothing to share: it costs more to start and to wait for than it saves, and an
OpenBLAS thread waits by spinning, so it burns CPU time that other work on the machine needed.
One thread is the default, set through threadpoolctl (the library scikit-learn uses for the same
job) at the entry points that do the work: training, evaluation, the demo, the lessons' training
functions and the exercise checkers. The count comes from, first to last: the `n` given (the
command line's `--threads N`), an enclosing `blas_threads` block, the HRL_THREADS environment
variable, then 1. Inside a block, a nested entry point keeps the enclosing count.
"""

import contextlib
import functools
import os

from threadpoolctl import threadpool_limits

ENV_VAR = "HRL_THREADS"
DEFAULT_THREADS = 1
_active = []   # the counts of the blocks we are inside, innermost last


def thread_count(n=None):
    """The thread count to use: n, else the enclosing block's, else $HRL_THREADS, else 1."""
    if n is None:
        if _active:
            return _active[-1]
        text = os.environ.get(ENV_VAR, "").strip()
        if not text:
            return DEFAULT_THREADS
        if not text.isdigit() or int(text) < 1:
            raise ValueError(f"{ENV_VAR}: expected a positive whole number of threads, got "
                             f"{text!r}")
        return int(text)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"threads: expected a positive whole number, got {n!r}")
    return n


@contextlib.contextmanager
def blas_threads(n=None):
    """Run the block with the BLAS (and OpenMP) thread pools limited to thread_count(n)."""
    count = thread_count(n)
    if _active and _active[-1] == count:   # already limited to this: nothing to change
        _active.append(count)
        try:
            yield count
        finally:
            _active.pop()
        return
    with threadpool_limits(limits=count):
        _active.append(count)
        try:
            yield count
        finally:
            _active.pop()


def limit_threads(fn):
    """Decorator: every call of fn runs inside blas_threads()."""
    @functools.wraps(fn)
    def limited(*args, **kwargs):
        with blas_threads():
            return fn(*args, **kwargs)

    return limited
