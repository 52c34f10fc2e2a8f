"""Report folders written safely: staged beside the target and moved into place whole.

A report is written into a fresh temporary folder next to the target folder ``DIR`` (same
file system), with a ``manifest.json`` (the model files and their SHA-256, the kcsusp
version, the date, the status and every file written), and renamed to ``DIR`` only when
complete. So an interrupted or failed run leaves ``DIR`` as it was, two runs never mix
their files, and nothing is written through a symlink. An existing ``DIR`` is replaced
only when it is empty, or when it holds an earlier kcsusp report (its manifest says so)
and ``force`` is given; a folder holding anything else is never touched.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import os
import re
import shutil
import tempfile
from pathlib import Path

from .errors import InputError

MANIFEST = "manifest.json"
#: the manifest's marker key and format version
FORMAT = "kcsusp-report"
FORMAT_VERSION = 1


def safe_slug(name: str, *, fallback: str = "model") -> str:
    """``name`` as a safe file-name part: letters, digits, ``-`` and ``_`` only (every other
    run of characters, dots and path separators included, becomes ``_``), no leading or
    trailing ``_`` or ``-``, at most 80 characters."""
    slug = re.sub(r"[^A-Za-z0-9-]+", "_", str(name)).strip("_-")[:80].strip("_-")
    return slug or fallback


def unique_slugs(names) -> list:
    """A safe slug per name, made distinct with ``_2``, ``_3``... where two coincide."""
    out, seen = [], set()
    for n in names:
        s = base = safe_slug(n)
        k = 2
        while s in seen:
            s = f"{base}_{k}"
            k += 1
        seen.add(s)
        out.append(s)
    return out


def sha256_of(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 16), b""):
            h.update(chunk)
    return h.hexdigest()


def read_manifest(folder: Path) -> dict | None:
    """The manifest of a report folder, or None when ``folder`` holds no kcsusp report."""
    p = folder / MANIFEST
    if p.is_symlink() or not p.is_file():
        return None
    try:
        doc = json.loads(p.read_text())
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    return doc if isinstance(doc, dict) and doc.get("format") == FORMAT else None


class ReportFolder:
    """The target folder of a report. :meth:`check` before the (long) run refuses a target
    that may not be written; :meth:`stage` gives the temporary folder to write into and
    :meth:`commit` moves it into place; :meth:`discard` removes it."""

    def __init__(self, target, *, force: bool = False):
        self.target = Path(target)
        self.force = force
        self.staging: Path | None = None

    def check(self):
        """Raise :class:`~kcsusp.errors.InputError` when the target may not be replaced."""
        t = self.target
        if t.is_symlink():
            raise InputError(f"--out {t}: is a symlink; give a real folder (a report is never written "
                             "through a link)")
        if not t.exists():
            if not t.parent.is_dir():
                raise InputError(f"--out {t}: the folder {t.parent} does not exist")
            return
        if not t.is_dir():
            raise InputError(f"--out {t}: exists and is not a folder")
        entries = list(t.iterdir())
        if not entries:
            return
        links = [e.name for e in _walk(t) if e.is_symlink()]
        if links:
            raise InputError(f"--out {t}: holds symlinks ({', '.join(sorted(links)[:3])}); a report folder is "
                             "never written through links: remove them or choose another folder")
        if read_manifest(t) is None:
            raise InputError(f"--out {t}: holds {len(entries)} entries that are not a kcsusp report; choose a "
                             "new or empty folder")
        if not self.force:
            raise InputError(f"--out {t}: holds an earlier kcsusp report; give --force to replace it, or "
                             "choose another folder")

    def stage(self) -> Path:
        """A fresh temporary folder beside the target, to write the report into."""
        self.check()
        self.target.parent.mkdir(parents=True, exist_ok=True)
        self.staging = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.partial-", dir=self.target.parent))
        return self.staging

    def commit(self, *, models, status: str, extra: dict | None = None) -> Path:
        """Write the manifest into the staged folder and move it into place as the target."""
        from . import __version__

        st = self.staging
        files = sorted(p for p in _walk(st) if p.is_file())
        doc = {"format": FORMAT, "format_version": FORMAT_VERSION, "kcsusp_version": __version__,
               "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
               "status": status,
               "models": [{"path": str(Path(m).resolve()), "sha256": sha256_of(m)} for m in models],
               **(extra or {}),
               "files": [{"path": p.relative_to(st).as_posix(), "sha256": sha256_of(p)} for p in files]}
        (st / MANIFEST).write_text(json.dumps(doc, indent=1) + "\n")
        self.check()  # again: another run may have written the target meanwhile
        t = self.target
        old = None
        if t.exists():
            if any(t.iterdir()):
                old = Path(tempfile.mkdtemp(prefix=f".{t.name}.old-", dir=t.parent))
                os.rename(t, old / "report")
            else:
                t.rmdir()
        try:
            os.rename(st, t)
        except OSError as exc:
            if old is not None and not t.exists():
                os.rename(old / "report", t)  # put the earlier report back
            raise InputError(f"--out {t}: could not move the finished report into place ({exc.strerror}); "
                             f"it is in {st}") from None
        self.staging = None
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return t

    def discard(self):
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging = None


def _walk(folder: Path):
    """Every entry under ``folder``, never following links."""
    for root, dirs, files in os.walk(folder, followlinks=False):
        for n in dirs + files:
            yield Path(root) / n
