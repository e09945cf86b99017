"""``exports.files``: atomic writes, the PNG encoder and the checks of output paths."""

import io
import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from staging_cases import killed_staging, killed_write

from exports.files import check_output_dir, check_output_file, png_bytes, write_png


@pytest.mark.parametrize("channels, mode", [(3, "RGB"), (4, "RGBA")])
def test_png_reads_back_as_the_same_pixels(channels, mode):
    pixels = np.random.default_rng(channels).integers(0, 256, (37, 53, channels), np.uint8)
    data = png_bytes(pixels)
    Image.open(io.BytesIO(data)).verify()  # the chunks' CRCs and structure
    image = Image.open(io.BytesIO(data))
    assert image.mode == mode and image.size == (53, 37)
    np.testing.assert_array_equal(np.asarray(image), pixels)


def test_write_png_writes_the_file_and_a_flat_picture_compresses(tmp_path):
    pixels = np.full((200, 300, 3), 255, np.uint8)
    pixels[50:150, 60:240] = (30, 90, 200)
    path = write_png(tmp_path / "picture.png", pixels)
    assert path.read_bytes() == png_bytes(pixels)
    assert path.stat().st_size < pixels.nbytes / 50
    np.testing.assert_array_equal(np.asarray(Image.open(path)), pixels)
    assert [p.name for p in path.parent.iterdir()] == ["picture.png"]


@pytest.mark.parametrize("pixels", [np.zeros((4, 4, 3)), np.zeros((4, 4), np.uint8),
                                    np.zeros((4, 4, 2), np.uint8), np.zeros((0, 4, 3), np.uint8)])
def test_png_refuses_other_pixels(pixels):
    with pytest.raises(ValueError, match="pass uint8"):
        png_bytes(pixels)


def test_an_output_file_is_refused_where_it_cannot_be_written(tmp_path):
    (tmp_path / "file").write_text("x")
    assert check_output_file(str(tmp_path / "new" / "a.json")) == tmp_path / "new" / "a.json"
    with pytest.raises(ValueError, match=r"is a directory, expected a file$"):
        check_output_file(tmp_path)
    with pytest.raises(ValueError, match=rf"^{tmp_path}/file/a.json: {tmp_path}/file is a "
                                         "file, not a folder$"):
        check_output_file(tmp_path / "file" / "a.json")


def test_an_output_dir_is_refused_where_it_cannot_be_filled(tmp_path, monkeypatch):
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("x")
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match=r"file: is a file, expected a directory$"):
        check_output_dir(tmp_path / "file")
    with pytest.raises(ValueError, match=r"not empty; pass overwrite=True to replace it$"):
        check_output_dir(tmp_path / "full")
    assert check_output_dir(tmp_path / "full", overwrite=True) == tmp_path / "full"
    assert check_output_dir(tmp_path / "full", replaces=False) == tmp_path / "full"
    monkeypatch.chdir(tmp_path / "full")
    with pytest.raises(ValueError, match=r"holds it, which overwrite=True would replace"):
        check_output_dir(tmp_path, overwrite=True)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_a_folder_without_write_permission_is_refused(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    try:
        with pytest.raises(ValueError, match=r"cannot write in .*locked \(permission denied\)$"):
            check_output_file(locked / "a.json")
        with pytest.raises(ValueError, match=r"locked: cannot write in it \(permission denied\)$"):
            check_output_dir(locked, replaces=False)
    finally:
        locked.chmod(0o700)


def test_write_npy_creates_the_folder(tmp_path):
    from exports.files import write_npy

    array = np.arange(6.0).reshape(2, 3)
    path = write_npy(tmp_path / "new" / "a.npy", array)
    np.testing.assert_array_equal(np.load(path), array)


def test_spreadsheet_cells_never_run():
    """Texts a spreadsheet would read as formulas get a leading quote; the rest is kept."""
    from exports.files import spreadsheet_cell

    for text in ("=HYPERLINK(\"http://x\")", "+cmd|' /C calc'!A0", "-2+3", "@SUM(A1)",
                 "\tx", "\rx"):
        assert spreadsheet_cell(text) == "'" + text
    for value in ("wheel", "", "a=b", -0.5, 3, None, True):
        assert spreadsheet_cell(value) == value


# -- temporaries and staging folders --------------------------------------------------------

LONG = "r" * 246 + ".npy"  # 250 bytes: a legal name, 5 bytes short of the limit


@pytest.mark.parametrize("name", [LONG, "x" * 255, "a." + "b" * 253, "é" * 125 + ".png"])
def test_a_temporary_name_fits_beside_any_legal_name(name):
    from exports.files import NAME_MAX, TEMPORARY_NAME, temporary_name

    temp = temporary_name(name)
    assert len(os.fsencode(temp)) <= NAME_MAX
    assert TEMPORARY_NAME.fullmatch(temp[:13]) and temp.startswith(".are-")
    if len(os.fsencode(name)) < 240:
        assert temp.endswith(Path(name).suffix)


def test_atomic_write_works_for_a_250_byte_name(tmp_path):
    from exports.files import write_npy, write_text_atomic

    array = np.arange(3.0)
    np.testing.assert_array_equal(np.load(write_npy(tmp_path / LONG, array)), array)
    assert write_text_atomic(tmp_path / ("t" * 255), "x").read_text() == "x"
    assert sorted(len(p.name) for p in tmp_path.iterdir()) == [250, 255]


def test_a_failed_write_names_the_target_not_the_temporary(tmp_path):
    import errno

    from exports.files import atomic_write

    def full(temp):
        temp.write_text("half")
        raise OSError(errno.ENOSPC, "No space left on device", str(temp))

    with pytest.raises(OSError) as failed:
        atomic_write(tmp_path / "a.txt", full, lambda temp: None)
    assert failed.value.filename == str(tmp_path / "a.txt")
    assert ".are-" not in str(failed.value)
    assert list(tmp_path.iterdir()) == []


def test_staging_left_by_a_killed_process_is_swept_and_nothing_else(tmp_path):
    from exports.files import STAGING_LOCK, Staging, is_staging, sweep_staging

    dead = killed_staging(tmp_path)
    assert is_staging(dead) and (dead / "new" / "robot.urdf").is_file()
    impostors = [tmp_path / ".are-0123abcd", tmp_path / ".are-4567cdef", tmp_path / "mine"]
    for folder in impostors:
        folder.mkdir()
        (folder / "keep.txt").write_text("mine")
    (impostors[1] / STAGING_LOCK).write_text("not ours")  # a lock file of other words
    (tmp_path / ".are-89abcdef").write_text("a file")
    with Staging(tmp_path) as live:  # in use: its lock held
        assert len(os.fsencode(live.path.name)) == 13
        assert sweep_staging(tmp_path) == [dead]
        assert live.new.is_dir() and is_staging(live.path)
    assert not live.path.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        ".are-0123abcd", ".are-4567cdef", ".are-89abcdef", "mine"]
    assert all((folder / "keep.txt").read_text() == "mine" for folder in impostors)


def test_a_killed_writes_temporary_is_swept_by_the_next_write_there_and_nothing_else(
        tmp_path):
    import fcntl

    from exports.files import write_text_atomic

    dead = killed_write(tmp_path, "robot.urdf")
    assert dead.parent == tmp_path and dead.suffix == ".urdf" and dead.read_text() == "half"
    (tmp_path / ".are-0123abcd").mkdir()  # a folder of that name (staging: its own sweep)
    (tmp_path / ".are-notes.txt").write_text("mine")
    (tmp_path / "are-4567cdef.txt").write_text("mine")
    (tmp_path / ".are-89abcdef.stl").symlink_to(tmp_path / "are-4567cdef.txt")
    kept = sorted(p.name for p in tmp_path.iterdir() if p != dead)
    writer = os.open(tmp_path, os.O_RDONLY | os.O_DIRECTORY)
    fcntl.flock(writer, fcntl.LOCK_SH)  # another writer at work in the folder
    write_text_atomic(tmp_path / "a.txt", "a")
    assert dead.exists()
    os.close(writer)
    write_text_atomic(tmp_path / "b.txt", "b")  # the next writer alone there sweeps it
    assert not dead.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*kept, "a.txt", "b.txt"])


def test_staging_leftovers_do_not_make_a_folder_non_empty(tmp_path):
    """A rerun after a killed ``are best`` is not refused for the leftover it sweeps."""
    from are_evo.bundle_folders import check_out
    from exports.files import holds_anything

    out = tmp_path / "best"
    out.mkdir()
    killed_staging(out)
    assert not holds_anything(out)
    assert check_output_dir(out) == out and check_out(out, False) == out
    (out / ".are-0123abcd").mkdir()  # not ours
    assert holds_anything(out)
    with pytest.raises(ValueError, match="not empty"):
        check_output_dir(out)
