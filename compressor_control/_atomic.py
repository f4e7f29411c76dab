"""Results on disk: a set of files appears complete or not at all.

:func:`file_set` stages a run's files in a hidden folder inside the output folder and
commits them by one rename: the staging folder, with a manifest of its files written last,
becomes the output folder's *pending set* (:data:`PENDING`). Only then are the files moved
into place, one by one; a run killed while they move leaves the pending set behind, and
whoever comes next -- the next run into that folder or a package reader such as
:func:`~compressor_control.calibration.read_record` -- finishes the moves before doing
anything else (:func:`complete_pending`). So a set is either not committed (the previous set
untouched, no partial file) or committed and completed, never mixed. Runs into one folder
commit one after the other (a lock on the folder); Ctrl-C and SIGTERM are held back while a
set commits, and a Ctrl-C that arrives then is raised afterwards as
:class:`InterruptedAfterWriting`, so a command can say truthfully that its results are on
disk (:func:`recording` lists the sets committed). The staging folders of killed runs are
removed by the next run (on POSIX systems, where a living run holds a lock on its own).
"""

import contextlib
import json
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
#: The committed set whose files are still being moved into place.
PENDING = ".compressor-control-pending"
#: The list of a set's files, written last into its staging folder.
MANIFEST = "manifest.json"
#: Without locks (Windows), a staging folder this old (s) belongs to a dead run.
STALE_AGE = 24 * 3600.0

_recorders = []  # the lists of committed folders that recording() blocks collect


class InterruptedAfterWriting(KeyboardInterrupt):
    """Ctrl-C arrived while a set was committing: the set was completed before it is raised.

    Attributes
    ----------
    directory : pathlib.Path
        The folder that holds the complete set.
    """

    def __init__(self, directory):
        super().__init__(f"interrupted after the results in {directory} were written")
        self.directory = Path(directory)


@contextmanager
def recording():
    """Yield a list that collects the folders into which sets are committed inside the block
    (in this process), for a command to report what is on disk when it is interrupted."""
    written = []
    _recorders.append(written)
    try:
        yield written
    finally:
        _recorders.remove(written)


@contextmanager
def file_set(directory):
    """Yield a staging folder; on success commit every file in it into ``directory`` as one set.

    On an exception (Ctrl-C included) before the commit nothing in ``directory`` changes and
    the staging folder is removed. Write plain files into the staging folder: the set is what
    makes them appear together. A set opened inside another's staging folder (``save_rig``
    into it) is that set's: its files appear with the outer set's.

    Raises
    ------
    IsADirectoryError
        If a file of the set would replace a folder in ``directory`` (nothing is written).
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
            with _locked(directory, blocking=True), _signals_held(directory):
                _complete(directory)  # a killed run's set first: ours replaces it
                _commit(staging, directory)
                _complete(directory)
                for written in _recorders:
                    written.append(directory)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _commit(staging, directory) -> None:
    """Check, write the manifest, and rename the staging folder to the pending set."""
    names = sorted(path.name for path in staging.iterdir())
    for name in names:
        target = directory / name
        if target.is_dir() and not target.is_symlink():
            raise IsADirectoryError(f"{target} is a folder; the results "
                                    f"({', '.join(names)}) were not written")
    with open(staging / MANIFEST, "w", encoding="utf-8") as file:
        json.dump({"files": names}, file)
        file.flush()
        os.fsync(file.fileno())
    for name in names:
        _public(staging / name)
    os.rename(staging, directory / PENDING)  # the commit: one rename


def complete_pending(directory) -> bool:
    """Finish moving a committed set into ``directory`` if a killed run left one; returns
    whether there was one. Readers of result files call this before they read."""
    directory = Path(directory)
    if not (directory / PENDING).exists():
        return False
    with _locked(directory, blocking=True), _signals_held(None):
        return _complete(directory)


def _complete(directory) -> bool:
    pending = directory / PENDING
    if not pending.is_dir():
        return False
    try:
        with open(pending / MANIFEST, encoding="utf-8") as file:
            names = json.load(file)["files"]
    except FileNotFoundError:  # pragma: no cover - the manifest precedes the rename
        names = []
    for name in names:
        if (pending / name).exists():
            os.replace(pending / name, directory / name)
    shutil.rmtree(pending)
    return True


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
def _signals_held(directory):
    """Defer SIGINT and SIGTERM until the block ends (in the main thread; elsewhere Python
    delivers no signals anyway). A Ctrl-C held back is raised at the end as
    :class:`InterruptedAfterWriting` when the block completed a set in ``directory``."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = {sig: signal.signal(sig, lambda number, frame: caught.append(number))
                for sig in (signal.SIGINT, signal.SIGTERM)}
    completed = False
    try:
        yield
        completed = True
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for number in caught[:1]:
            if (number == signal.SIGINT and completed and directory is not None
                    and previous[number] is signal.default_int_handler):
                raise InterruptedAfterWriting(directory)
            os.kill(os.getpid(), number)  # delivered now, to the restored handler


def _public(path) -> None:
    """The permissions of a normal new file (mkstemp's and mkdtemp's are private)."""
    umask = os.umask(0)
    os.umask(umask)
    with contextlib.suppress(OSError):
        os.chmod(path, 0o666 & ~umask)
