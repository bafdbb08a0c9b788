"""Zip archives of a session's files: packing, and the checks an uploaded archive must pass before use.

Only JSON and .npz files travel (:data:`ARCHIVE_SUFFIXES`); the Rerun recording is rebuilt, not trusted.
An archive is read into memory under size caps, so a bad one is refused before anything is written: each
member is decompressed in chunks and refused as soon as it outgrows the size it declares or the caps (a zip
bomb costs at most the cap), and at most :data:`MAX_MEMBERS` members are read.
"""

import io
import os
import shutil
import stat
import tempfile
import zipfile
import zlib
from collections.abc import Mapping
from pathlib import Path

from studio.exceptions import InvalidInput
from studio.store.files import atomic_write, check_relpath, fsync_dir

ARCHIVE_SUFFIXES = (".json", ".jsonl", ".npz")
MAX_MEMBERS = 2000
"""Most members an archive may hold (a session of 1000 demonstrations, its reproductions and runs)."""
CHUNK = 1 << 16


def pack_archive(files: Mapping[str, bytes]) -> bytes:
    """A deflated zip archive holding ``files`` (relative name -> content)."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as z:
        for relpath, content in files.items():
            z.writestr(relpath, content)
    return buffer.getvalue()


def read_archive(
    data: bytes, required: str, *, max_file_bytes: int, max_archive_bytes: int
) -> dict[str, bytes]:
    """The members of a zip archive (name -> content), checked.

    Checked: the archive size, member names (:func:`studio.store.files.check_relpath`, JSON or .npz only, no
    duplicates, no directories or symlinks), member and total uncompressed sizes, and that ``required`` is
    present. Contents are not parsed.

    Raises
    ------
    InvalidInput
        Naming the archive or the offending member.
    """
    if len(data) > max_archive_bytes:
        raise InvalidInput(f"archive: {len(data)} bytes, at most {max_archive_bytes}", field="archive")
    try:
        z = zipfile.ZipFile(io.BytesIO(data))
    except zipfile.BadZipFile as exc:
        raise InvalidInput(f"archive: not a zip file ({exc})", field="archive") from exc
    members: dict[str, bytes] = {}
    total = 0
    with z:
        if len(z.infolist()) > MAX_MEMBERS:
            raise InvalidInput(
                f"archive: {len(z.infolist())} members, at most {MAX_MEMBERS}", field="archive"
            )
        for info in z.infolist():
            name = info.filename
            if stat.S_ISLNK(info.external_attr >> 16) or info.is_dir():
                raise InvalidInput(f"archive member {name[:80]!r}: links and directories are refused")
            check_relpath(name)
            if not name.endswith(ARCHIVE_SUFFIXES) or name in members:
                raise InvalidInput(
                    f"archive member {name!r}: only unique .json, .jsonl and .npz files are accepted"
                )
            total += info.file_size
            if info.file_size > max_file_bytes or total > max_archive_bytes:
                raise InvalidInput(
                    f"archive member {name!r}: over the size cap ({max_file_bytes} bytes per file, "
                    f"{max_archive_bytes} in all)",
                    field="archive",
                )
            members[name] = _read_member(z, info, min(info.file_size, max_file_bytes))
    if required not in members:
        raise InvalidInput(f"archive: no {required}", field="archive")
    return members


def install_directory(directory: Path, files: Mapping[str, bytes]) -> None:
    """Create ``directory`` holding ``files`` (relative name -> content), all or nothing.

    The files are written into a hidden staging sibling, which is then renamed to ``directory``; the rename
    fails rather than merges if ``directory`` exists. On any failure the staging directory is removed.
    """
    staging = Path(tempfile.mkdtemp(dir=directory.parent, prefix=".import-"))
    try:
        for name, content in files.items():
            target = staging / name
            target.parent.mkdir(exist_ok=True)
            atomic_write(target, lambda f, content=content: f.write(content))
        os.rename(staging, directory)
        fsync_dir(directory.parent)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def _read_member(z: zipfile.ZipFile, info: zipfile.ZipInfo, limit: int) -> bytes:
    """The bytes of one member, decompressed in chunks; refused once more than ``limit`` (what it declares,
    within the cap) come out, before the rest is inflated."""
    chunks, size = [], 0
    try:
        with z.open(info) as f:
            while chunk := f.read(CHUNK):
                size += len(chunk)
                if size > limit:
                    raise InvalidInput(
                        f"archive member {info.filename!r}: larger than the {info.file_size} bytes it "
                        "declares (or over the cap)",
                        field="archive",
                    )
                chunks.append(chunk)
    except (zipfile.BadZipFile, OSError, EOFError, RuntimeError, zlib.error) as exc:
        raise InvalidInput(
            f"archive member {info.filename!r}: cannot be read ({exc})", field="archive"
        ) from exc
    return b"".join(chunks)
