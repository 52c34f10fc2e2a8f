"""Reading input files safely: only regular files, never more than a size limit, text
decoded with a one-line error naming the file when it is not what it should be.

Model files are small (a shipped hardpoint file is 2-3 kB, a URDF 3-11 kB), so a limit
of a few megabytes refuses a wrong path (``/dev/zero``, a FIFO, a directory, a video)
at once instead of hanging or filling memory.
"""

from __future__ import annotations

import codecs
import os
import stat
from pathlib import Path

from .errors import ModelFileError

#: largest model file read [bytes]
MAX_MODEL_BYTES = 4 * 1024 * 1024


def read_bytes(path, *, limit: int | None = None) -> bytes:
    """The bytes of the regular file ``path`` (at most ``limit`` bytes, else an error).

    Raises :class:`~kcsusp.errors.ModelFileError` naming the file when it does not exist,
    is not a regular file (a directory, device, FIFO or socket) or is larger than ``limit``.
    """
    limit = MAX_MODEL_BYTES if limit is None else limit
    path = Path(path)
    source = str(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise ModelFileError("file not found", source=source) from None
    except OSError as exc:
        raise ModelFileError(f"cannot read: {exc.strerror or exc}", source=source) from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file (a device, FIFO or socket)"
        raise ModelFileError(f"is {kind}; a model file must be a regular file", source=source)
    if st.st_size > limit:
        raise ModelFileError(f"is {st.st_size} bytes, larger than the {limit} bytes a model file may have",
                             source=source)
    try:
        with open(path, "rb") as fh:
            data = fh.read(limit + 1)
    except OSError as exc:
        raise ModelFileError(f"cannot read: {exc.strerror or exc}", source=source) from None
    if len(data) > limit:  # grew while we looked
        raise ModelFileError(f"is larger than the {limit} bytes a model file may have", source=source)
    return data


def read_utf8(path, *, what: str = "a TOML file", limit: int | None = None) -> str:
    """The text of ``path``, which must be UTF-8 (an optional byte-order mark is dropped)."""
    data = read_bytes(path, limit=limit)
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8):]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ModelFileError(f"is not UTF-8 text ({what} must be UTF-8): byte 0x{data[exc.start]:02x} at "
                             f"offset {exc.start}", source=str(path)) from None


def read_xml_text(path, *, limit: int | None = None) -> str:
    """The text of an XML file in UTF-8 or UTF-16 (told by its byte-order mark), with the
    encoding declaration dropped so that the text parses as the string it now is."""
    import re

    data = read_bytes(path, limit=limit)
    encoding = "utf-8"
    for bom, enc in ((codecs.BOM_UTF8, "utf-8-sig"), (codecs.BOM_UTF16_LE, "utf-16"),
                     (codecs.BOM_UTF16_BE, "utf-16")):
        if data.startswith(bom):
            encoding = enc
            break
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as exc:
        raise ModelFileError(f"is not {encoding.upper().replace('-SIG', '')} text: undecodable byte at offset "
                             f"{exc.start} (an XML file is UTF-8, or UTF-16 with a byte-order mark)",
                             source=str(path)) from None
    # the declaration names the byte encoding, which no longer applies to decoded text
    return re.sub(r"^\s*<\?xml[^>]*\?>", "", text, count=1)
