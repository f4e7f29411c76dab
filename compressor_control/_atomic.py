"""Results on disk: a set of files appears complete or not at all.

:func:`file_set` stages a run's files in a hidden folder inside the output folder and moves
them in together at the end, one run after another (a lock on the output folder), with
Ctrl-C and SIGTERM held back while they move: a failed or interrupted run leaves the previous
set untouched and no partial file; the staging folders of killed runs are removed by the next
run (on POSIX systems, where a living run holds a lock on its own).
"""

import contextlib
import os
import shutil
import signal
import tempfile
import threading
import time
from contextlib import contextmanager
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: stale staging folders go by age
    fcntl = None

#: Prefix of the hidden staging folders.
STAGING = ".compressor-control-staging-"
#: Without locks (Windows), a staging folder this old (s) belongs to a dead run.
STALE_AGE = 24 * 3600.0


@contextmanager
def file_set(directory):
    """Yield a staging folder; on success move every file in it into ``directory`` as one set.

    On an exception (Ctrl-C included) nothing in ``directory`` changes and the staging
    folder is removed. Write plain files into the staging folder: the set is what makes them
    appear together. A set opened inside another's staging folder (``save_rig`` into it) is
    that set's: its files appear with the outer set's.
    """
    directory = Path(directory)
    if directory.name.startswith(STAGING):  # inside another set: that set is the atomic one
        yield directory
        return
    directory.mkdir(parents=True, exist_ok=True)
    remove_stale_staging(directory)
    staging = Path(tempfile.mkdtemp(prefix=STAGING, dir=directory))
    try:
        with _locked(staging, blocking=False):  # alive: not stale
            yield staging
            with _locked(directory, blocking=True), _signals_held():
                for path in sorted(staging.iterdir()):
                    _public(path)
                    os.replace(path, directory / path.name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def remove_stale_staging(directory) -> None:
    """Remove the staging folders in ``directory`` whose runs have died."""
    for path in Path(directory).glob(f"{STAGING}*"):
        if not path.is_dir():
            continue
        if fcntl is None:
            if time.time() - path.stat().st_mtime > STALE_AGE:
                shutil.rmtree(path, ignore_errors=True)
            continue
        try:
            with _locked(path, blocking=False):
                shutil.rmtree(path, ignore_errors=True)
        except (BlockingIOError, FileNotFoundError):
            pass  # a living run's, or gone meanwhile


@contextmanager
def _locked(path, *, blocking):
    """An exclusive lock on the folder ``path`` (a no-op without fcntl)."""
    if fcntl is None:
        yield
        return
    fd = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | (0 if blocking else fcntl.LOCK_NB))
        yield
    finally:
        os.close(fd)


@contextmanager
def _signals_held():
    """Defer SIGINT and SIGTERM until the block ends (in the main thread; elsewhere Python
    delivers no signals anyway)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = {sig: signal.signal(sig, lambda number, frame: caught.append(number))
                for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for number in caught[:1]:
            os.kill(os.getpid(), number)  # delivered now, to the restored handler


def _public(path) -> None:
    """The permissions of a normal new file (mkstemp's and mkdtemp's are private)."""
    umask = os.umask(0)
    os.umask(umask)
    with contextlib.suppress(OSError):
        os.chmod(path, 0o666 & ~umask)
