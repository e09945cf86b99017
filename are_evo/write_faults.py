"""What a failed write says beyond the error's own words: SQLite names a write that the
disk's space or a file-size limit stopped only as a bare "disk I/O error", so the
command line's one-line error adds the facts that likely explain it
(:func:`write_failure`).
"""

from __future__ import annotations

import resource
import shutil
import sqlite3
from pathlib import Path

#: SQLite's errors that a write beyond the disk's space or the file-size limit gives.
_WRITE_ERRORS = ("SQLITE_FULL", "SQLITE_IOERR", "SQLITE_IOERR_WRITE", "SQLITE_IOERR_FSYNC",
                 "SQLITE_IOERR_TRUNCATE")


def write_failure(error: sqlite3.Error, where: str | Path) -> str:
    """What a failed write to a database says: SQLite's words, and the facts that likely
    explain them where they hide the cause (a file that may grow no more fails as a bare
    "disk I/O error"): the device's space nearly gone, or a file-size limit set.

    Args:
        error: what SQLite raised.
        where: the database, or the folder it is in.
    """
    if getattr(error, "sqlite_errorname", "") not in _WRITE_ERRORS:
        return str(error)
    folder = Path(where)
    while not folder.is_dir() and folder != folder.parent:
        folder = folder.parent
    try:
        if shutil.disk_usage(folder).free < 1 << 20:
            return f"{error} (no space left on the device)"
    except OSError:
        pass
    limit, _ = resource.getrlimit(resource.RLIMIT_FSIZE)
    if limit != resource.RLIM_INFINITY:
        return f"{error} (files may not grow beyond {limit} bytes here: ulimit -f)"
    return str(error)
