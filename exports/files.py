"""Writing files so that nothing half-written is ever left at the target path, the
staging folders a directory is built in, the checks of an output file or folder made
before any work starts, and CSV cells no spreadsheet runs.

Temporary files and staging folders have short names of a fixed length (``.are-`` and
8 hexadecimal digits, a temporary file keeping its target's suffix when it fits), so
that any name the file system accepts as a target works: none adds to the target's
name. What a killed writer leaves is removed by the next writer in the same folder that
finds no other at work there (a temporary file) or its lock free (a staging folder).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import re
import secrets
import shutil
import stat
import struct
import zlib
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np


def atomic_write(path: str | Path, write: Callable[[Path], object],
                 check: Callable[[Path], None]) -> Path:
    """Write a file through a temporary sibling that replaces ``path`` only once checked.

    The temporary file sits in the target's folder (same suffix), so relative references
    from it (mesh files) resolve as they will from ``path``.

    Args:
        path: the file to write.
        write: writes the content to the temporary path it is given.
        check: validates the temporary file; raises to refuse it.

    Returns:
        ``path`` as a Path.

    Raises:
        Exception: whatever ``write`` or ``check`` raise; ``path`` is then left untouched.
    """
    return atomic_write_all([path], lambda _, temp: write(temp),
                            lambda temps: check(temps[0]))[0]


def atomic_write_all(paths: Sequence[str | Path], write: Callable[[int, Path], object],
                     check: Callable[[list[Path]], None]) -> list[Path]:
    """Write several files through temporary siblings, checked together; each replaces
    its path only once all of them pass (a batch of small files is checked at once).

    Args:
        paths: the files to write.
        write: writes the content of ``paths[i]`` to the temporary path it is given, as
            ``write(i, temp)``.
        check: validates the temporary files (in the order of ``paths``); raises to refuse
            them.

    Returns:
        ``paths`` as Paths.

    Raises:
        Exception: whatever ``write`` or ``check`` raise; every path is then left untouched.
    """
    targets = [Path(path) for path in paths]
    # fresh names the writer creates itself, so the files get the usual permissions
    temps = [t.with_name(temporary_name(t.name)) for t in targets]
    with _writing_in([t.parent for t in targets]):
        try:
            for i, temp in enumerate(temps):
                write(i, temp)
            check(temps)
            for temp, target in zip(temps, targets, strict=True):
                os.replace(temp, target)
        except OSError as exc:  # named by its target, never by the temporary
            for name in ("filename", "filename2"):
                if getattr(exc, name) is not None and Path(getattr(exc, name)) in temps:
                    setattr(exc, name, str(targets[temps.index(Path(getattr(exc, name)))]))
            raise
        finally:
            for temp in temps:
                temp.unlink(missing_ok=True)
    return targets


NAME_MAX = 255
"""The longest file name (bytes) of the usual file systems (ext4, XFS, Btrfs, APFS, tmpfs)."""
TEMPORARY_NAME = re.compile(r"\.are-[0-9a-f]{8}")
"""The names of staging folders (a temporary file adds its target's suffix)."""
TEMPORARY_FILE = re.compile(TEMPORARY_NAME.pattern + r"(\.[^.]*)?")
"""The names of temporary files (:func:`temporary_name`)."""


def temporary_name(name: str) -> str:
    """A fresh hidden name for a temporary sibling of the file ``name``: ``.are-`` and 8
    random hexadecimal digits (13 bytes), then ``name``'s suffix when the whole fits in
    :data:`NAME_MAX` bytes (writers such as ``numpy.save`` or Matplotlib go by it)."""
    stem = f".are-{secrets.token_hex(4)}"
    suffix = Path(name).suffix
    return stem + suffix if len(os.fsencode(stem + suffix)) <= NAME_MAX else stem


@contextlib.contextmanager
def _writing_in(folders: Sequence[Path]) -> Iterator[None]:
    """Hold a shared ``flock`` on each folder while temporaries are written in it; first,
    where nobody holds one (no writer at work there), remove the temporary files that
    killed writers left (:func:`sweep_temporaries`). Where a folder cannot be opened or
    locked (some network file systems), nothing is swept there by anyone."""
    locks: list[int] = []
    try:
        for folder in dict.fromkeys(folders):
            try:
                locks.append(os.open(folder, os.O_RDONLY | os.O_DIRECTORY))
            except OSError:
                continue
            try:
                fcntl.flock(locks[-1], fcntl.LOCK_EX | fcntl.LOCK_NB)
                sweep_temporaries(folder)
            except OSError:
                pass  # another writer is at work there, or no locks: nothing swept
            with contextlib.suppress(OSError):
                fcntl.flock(locks[-1], fcntl.LOCK_SH)
        yield
    finally:
        for fd in locks:
            os.close(fd)


def sweep_temporaries(folder: str | Path) -> list[Path]:
    """Remove the temporary files (:data:`TEMPORARY_FILE`, regular files only) in
    ``folder``. Only for a caller holding the folder's exclusive ``flock``, which every
    writer of temporaries shares while it writes (:func:`atomic_write_all` does both).

    Returns:
        the files removed.
    """
    removed: list[Path] = []
    with os.scandir(folder) as entries:
        for entry in entries:
            if TEMPORARY_FILE.fullmatch(entry.name) and entry.is_file(follow_symlinks=False):
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(entry.path)
                    removed.append(Path(entry.path))
    return removed


STAGING_LOCK = "are-staging.lock"
"""The file in a staging folder that marks it as the toolkit's; its writer holds an
exclusive ``flock`` on it while the folder is in use."""
STAGING_TEXT = b"A folder ARE builds an output in; the next export removes it once unused.\n"
"""What :data:`STAGING_LOCK` holds (a lock file without it is not one of ours)."""


class Staging:
    """A private folder, ``.are-<8 hex>`` in ``parent``, that a directory is built in
    before it is renamed into place (the same file system, so the rename is atomic).

    It holds :data:`STAGING_LOCK`, locked while the folder is in use, and the folders
    ``new`` (what is built, created empty) and ``old`` (free, for what a replacement moves
    aside). Leftovers of a killed process (its lock released by the kernel) are removed by
    :func:`sweep_staging`; :meth:`close` removes the folder and everything in it.

    Use it as a context manager; the staging path never has to appear in a message
    (:meth:`hide`).
    """

    def __init__(self, parent: str | Path):
        parent = Path(parent)
        while True:
            path = parent / f".are-{secrets.token_hex(4)}"
            try:
                path.mkdir(mode=0o700)
                break
            except FileExistsError:
                continue
        self.path = path
        self._lock = -1
        self._kept = False
        try:
            self._lock = os.open(path / STAGING_LOCK, os.O_WRONLY | os.O_CREAT | os.O_EXCL
                                 | os.O_NOFOLLOW, 0o600)
            with contextlib.suppress(OSError):  # no locks (some network file systems):
                fcntl.flock(self._lock, fcntl.LOCK_EX)  # then no sweeper takes it either
            os.write(self._lock, STAGING_TEXT)  # from now on it is recognised as ours
            self.new.mkdir()  # an ordinary folder: the usual permissions
        except BaseException:
            self.close()
            raise

    @property
    def new(self) -> Path:
        """The folder the output is built in."""
        return self.path / "new"

    @property
    def old(self) -> Path:
        """A free path for what a replacement moves aside (removed with the folder)."""
        return self.path / "old"

    def hide(self, error: BaseException, target: str | Path) -> BaseException:
        """``error`` naming ``target`` where it names :attr:`new` (an OSError's file names,
        the text of a ValueError); the same object when it does not."""
        new, place = str(self.new), str(target)
        if isinstance(error, OSError):
            for name in ("filename", "filename2"):
                value = getattr(error, name)
                if isinstance(value, str) and value.startswith(new):
                    setattr(error, name, place + value[len(new):])
            return error
        text = str(error)
        if isinstance(error, ValueError) and new in text:
            with contextlib.suppress(Exception):  # an exception type of other arguments
                return type(error)(text.replace(new, place))
        return error

    def keep(self, path: Path) -> Path:
        """Keep ``path``, inside the folder, from its removal (what a replacement moved
        aside and could not put back): renamed beside the folder as
        ``are-kept-<8 hex>``, or else the whole folder kept, no longer marked as staging.

        Returns:
            where it is now.
        """
        kept = self.path.parent / f"are-kept-{secrets.token_hex(4)}"
        try:
            os.rename(path, kept)
            return kept
        except OSError:
            self._kept = True
            with contextlib.suppress(OSError):
                (self.path / STAGING_LOCK).unlink()
            return path

    def close(self) -> None:
        """Remove the folder with everything left in it (unless :meth:`keep` could not
        move what it keeps out), then release the lock."""
        if not self._kept:
            shutil.rmtree(self.path, ignore_errors=True)
        if self._lock >= 0:
            os.close(self._lock)
            self._lock = -1

    def __enter__(self) -> Staging:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def is_staging(path: str | Path) -> bool:
    """Whether ``path`` is a staging folder of the toolkit (:class:`Staging`): its name,
    a real folder, and its lock file holding :data:`STAGING_TEXT`."""
    path = Path(path)
    if not TEMPORARY_NAME.fullmatch(path.name) or path.is_symlink() or not path.is_dir():
        return False
    try:
        with _open_lock(path) as fd:
            return stat.S_ISREG(os.fstat(fd).st_mode) \
                and os.pread(fd, len(STAGING_TEXT) + 1, 0) == STAGING_TEXT
    except OSError:
        return False


@contextlib.contextmanager
def _open_lock(path: Path) -> Iterator[int]:
    fd = os.open(path / STAGING_LOCK, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    try:
        yield fd
    finally:
        os.close(fd)


def sweep_staging(parent: str | Path) -> list[Path]:
    """Remove the staging folders in ``parent`` that a killed process left: those that
    :func:`is_staging` recognises and whose lock nobody holds. Nothing else is touched,
    nor a folder in use (its lock held), nor anything where locks are not supported.

    Returns:
        the folders removed.
    """
    removed: list[Path] = []
    try:
        entries = sorted(Path(parent).iterdir())
    except OSError:
        return removed
    for entry in entries:
        if not is_staging(entry):
            continue
        try:
            with _open_lock(entry) as fd:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # fails while in use
                if not os.path.samestat(os.fstat(fd), os.stat(entry / STAGING_LOCK,
                                                              follow_symlinks=False)):
                    continue  # removed and made again since we opened it
                shutil.rmtree(entry, ignore_errors=True)
                removed.append(entry)
        except OSError:
            continue
    return removed


def holds_anything(directory: str | Path) -> bool:
    """Whether the folder ``directory`` holds anything but staging folders
    (:func:`is_staging`, which the next export removes)."""
    return any(not is_staging(entry) for entry in Path(directory).iterdir())


def rename_error(error: OSError, target: str | Path) -> str:
    """The one line that says why a folder could not be renamed onto ``target``."""
    if error.errno in (errno.ENOTEMPTY, errno.EEXIST):
        return f"{target}: exists and is not empty; pass overwrite=True to replace it"
    if error.errno == errno.ENOTDIR:
        return f"{target}: is a file, expected a directory"
    return f"{target}: cannot write it ({error.strerror or error})"


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (creating the parent folder)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write(path, lambda temp: temp.write_text(text), lambda temp: None)


def write_npy(path: str | Path, array: np.ndarray) -> Path:
    """Write ``array`` as a ``.npy`` file atomically (creating the parent folder)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write(path, lambda temp: np.save(temp, array), lambda temp: None)


def _unwritable(path: Path) -> str:
    """Why ``path`` cannot be written: its file system is read-only, or else the
    permissions say no."""
    try:
        read_only = bool(os.statvfs(path).f_flag & os.ST_RDONLY)
    except OSError:
        read_only = False
    return "read-only file system" if read_only else "permission denied"


def _writable_place(target: Path) -> None:
    """Refuse a path whose nearest existing ancestor is a file or cannot be written."""
    ancestor = target.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise ValueError(f"{target}: {ancestor} is a file, not a folder")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise ValueError(f"{target}: cannot write in {ancestor} ({_unwritable(ancestor)})")


def check_output_file(path: str | Path) -> Path:
    """Refuse, before any work, a file that cannot be written: an existing directory, a
    path under a file, a folder without write permission.

    Args:
        path: the file to write.

    Returns:
        ``path`` as a Path.

    Raises:
        ValueError: naming the path and the problem.
    """
    target = Path(path)
    if target.is_dir():
        raise ValueError(f"{target}: is a directory, expected a file")
    if target.exists() and not os.access(target, os.W_OK):
        raise ValueError(f"{target}: cannot write it ({_unwritable(target)})")
    _writable_place(target)
    return target


def check_output_dir(path: str | Path, *, overwrite: bool = False, replaces: bool = True
                     ) -> Path:
    """Refuse, before any work, a directory that cannot be filled: a file, a place without
    write permission; for a directory the work ``replaces``, also a non-empty one without
    ``overwrite`` and the current directory (or one holding it). Staging folders that an
    earlier export left (:func:`is_staging`) do not count: the next export removes them.

    The check is made once; what the work does when the directory changes meanwhile is
    the work's (an export bundle: :func:`exports.bundle.export_bundle`).

    Args:
        path: the directory to fill.
        overwrite: whether a non-empty directory may be replaced.
        replaces: whether the work replaces the directory (an export bundle), rather than
            adding to it (a run, a report).

    Returns:
        ``path`` as a Path.

    Raises:
        ValueError: naming the path and the problem.
    """
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise ValueError(f"{target}: is a file, expected a directory")
    if replaces and target.is_dir() and holds_anything(target):
        if not overwrite:
            raise ValueError(f"{target}: exists and is not empty; pass overwrite=True to "
                             "replace it")
        if Path.cwd().resolve().is_relative_to(target.resolve()):
            raise ValueError(f"{target}: is the current directory or holds it, which "
                             "overwrite=True would replace; choose another directory")
    if target.exists() and not os.access(target, os.W_OK | os.X_OK):
        raise ValueError(f"{target}: cannot write in it ({_unwritable(target)})")
    _writable_place(target)
    return target


def write_png(path: str | Path, pixels: np.ndarray) -> Path:
    """Write uint8 RGB or RGBA pixels (h, w, 3 or 4) as a PNG, atomically (:func:`png_bytes`).

    Raises:
        ValueError: pixels of another type or shape.
    """
    data = png_bytes(pixels)
    return atomic_write(path, lambda temp: temp.write_bytes(data), lambda temp: None)


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_bytes(pixels: np.ndarray, *, level: int = 3) -> bytes:
    """uint8 RGB or RGBA pixels (h, w, 3 or 4) as the bytes of a PNG file.

    Every row is left unfiltered (PNG filter type 0) and the rows deflated at ``level``.
    The pictures written here, flat-shaded solids on white, come out as small as Pillow
    makes them at its fastest level, in a third of the time: Pillow tries every filter on
    every row, which costs more than the compression on such pictures.

    Raises:
        ValueError: pixels of another type or shape.
    """
    pixels = np.asarray(pixels)
    if pixels.dtype != np.uint8 or pixels.ndim != 3 or pixels.shape[2] not in (3, 4) \
            or not pixels.size:
        raise ValueError(f"pixels of {pixels.dtype} {pixels.shape}: pass uint8 (h, w, 3) "
                         "RGB or (h, w, 4) RGBA, h and w at least 1")
    height, width, channels = pixels.shape
    rows = np.zeros((height, 1 + width * channels), dtype=np.uint8)  # column 0: filter type
    rows[:, 1:] = pixels.reshape(height, -1)
    header = struct.pack(">IIBBBBB", width, height, 8, 2 if channels == 3 else 6, 0, 0, 0)
    return PNG_SIGNATURE + b"".join(_png_chunk(kind, data) for kind, data in (
        (b"IHDR", header), (b"IDAT", zlib.compress(rows.tobytes(), level)), (b"IEND", b"")))


def _png_chunk(kind: bytes, data: bytes) -> bytes:
    """A PNG chunk: length, type, data and the CRC-32 of type and data."""
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
"""The first characters that make a spreadsheet read a cell as a formula."""


def spreadsheet_cell(value: Any) -> Any:
    """A CSV cell that no spreadsheet runs: a text beginning with a formula character
    (:data:`FORMULA_START`, such as ``=HYPERLINK(...)`` or ``@SUM(...)``) gets a leading
    ``'``, as OWASP advises against CSV injection; numbers and other texts are unchanged.

    Args:
        value: the cell's value.

    Returns:
        the value to write.
    """
    if isinstance(value, str) and value.startswith(FORMULA_START):
        return "'" + value
    return value
