"""An exclusive, advisory lock on a run folder, held for the whole of a training run.

    with RunLock(folder) as lock:     # RunLockError at once if another process holds it
        ...                           # lock.took_over: pid of a dead holder whose file was left

The lock is `fcntl.flock` on the file `<folder>/.lock`, which holds the holder's process id.
The operating system drops a flock when its process ends, however it ends (even kill -9), so a
lock file left by a dead process is never mistaken for a live holder: the next run takes the
lock over and says so. The file is removed when the lock is released.
"""

import fcntl
import os

LOCK_NAME = ".lock"


class RunLockError(RuntimeError):
    """The folder is locked by a running process; `pid` is its process id (None if unknown)."""

    def __init__(self, folder, pid):
        who = f"process {pid}" if pid else "another process"
        super().__init__(f"{folder!r} is in use by another training run ({who} holds "
                         f"{os.path.join(folder, LOCK_NAME)!r}); wait for it to end or choose "
                         f"another folder")
        self.folder, self.pid = folder, pid


class RunLock:
    def __init__(self, folder):
        self.folder = os.fspath(folder)
        self.path = os.path.join(self.folder, LOCK_NAME)
        self.fd = None
        self.took_over = None

    def acquire(self):
        os.makedirs(self.folder, exist_ok=True)
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                pid = _read_pid(fd)
                os.close(fd)
                raise RunLockError(self.folder, pid) from None
            if _same_file(fd, self.path):
                break
            os.close(fd)   # the holder removed the file between our open and flock: again
        left = _read_pid(fd)
        if left and left != os.getpid():
            self.took_over = left
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self.fd = fd
        return self

    def release(self):
        if self.fd is None:
            return
        try:
            os.remove(self.path)     # still ours: nobody else can hold it while we do
        except FileNotFoundError:
            pass
        os.close(self.fd)            # closing drops the flock
        self.fd = None

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()


def _same_file(fd, path):
    try:
        return os.fstat(fd).st_ino == os.stat(path).st_ino
    except FileNotFoundError:
        return False


def _read_pid(fd):
    try:
        text = os.pread(fd, 32, 0).decode().strip()
        return int(text) if text.isdigit() else None
    except (OSError, UnicodeDecodeError):
        return None
