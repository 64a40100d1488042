"""Resumable, checksummed HTTP downloads (standard library only).

A download goes to ``<name>.part`` first; a later call resumes it with an HTTP ``Range`` request
and renames it once complete. Checksums live in a plain ``SHA256SUMS`` manifest (the format of
``sha256sum``): a file with an entry is verified against it, a file without one gets recorded.
"""

from __future__ import annotations

import hashlib
import http.client
import re
import shutil
import urllib.error
import urllib.request
from collections.abc import Callable
from pathlib import Path

CHUNK = 1 << 16
MANIFEST_NAME = "SHA256SUMS"
_CONTENT_RANGE = re.compile(r"bytes (\d+)-(\d+)/(\d+|\*)")

Progress = Callable[[int, int | None], None]  # (bytes so far, total bytes or None)


class DownloadError(RuntimeError):
    """A file could not be fetched; the message names the URL and the cause."""


class ChecksumError(DownloadError):
    """A downloaded file's sha256 differs from the manifest's entry."""


def sha256_file(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(CHUNK), b""):
            digest.update(block)
    return digest.hexdigest()


def read_manifest(path: Path) -> dict[str, str]:
    """``SHA256SUMS`` -> {file name: hex digest}; an absent file is an empty manifest."""
    if not path.is_file():
        return {}
    entries: dict[str, str] = {}
    for lineno, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip() or line.startswith("#"):
            continue
        parts = line.split(maxsplit=1)
        if len(parts) != 2 or not re.fullmatch(r"[0-9a-fA-F]{64}", parts[0]):
            raise ValueError(f"{path}:{lineno}: expected '<sha256>  <name>', got {line!r}")
        entries[parts[1].strip().lstrip("*")] = parts[0].lower()
    return entries


def write_manifest(path: Path, entries: dict[str, str]) -> None:
    lines = [f"{digest}  {name}" for name, digest in sorted(entries.items())]
    path.write_text("\n".join(lines) + "\n")


def _open(url: str, start: int, timeout_s: float):
    request = urllib.request.Request(url, headers={"User-Agent": "panama-data/1"})
    if start > 0:
        request.add_header("Range", f"bytes={start}-")
    try:
        return urllib.request.urlopen(request, timeout=timeout_s)
    except urllib.error.HTTPError as exc:
        if exc.code == 416 and start > 0:
            return exc  # the partial file may already be complete; the caller checks
        raise DownloadError(f"cannot download {url}: HTTP {exc.code} {exc.reason}") from exc
    except (urllib.error.URLError, OSError) as exc:
        reason = getattr(exc, "reason", exc)
        raise DownloadError(
            f"cannot download {url}: {reason} (no internet access? set a reachable base URL, "
            "or copy the archives into the destination folder by hand)"
        ) from exc


def download(
    url: str, dest: Path, *, timeout_s: float = 60.0, progress: Progress | None = None
) -> Path:
    """Fetch ``url`` into ``dest``, resuming ``dest.part`` if a previous try left one.

    Returns ``dest``. Raises DownloadError naming the URL and the cause (offline, HTTP error,
    connection dropped; a dropped connection keeps the ``.part`` file for the next try).
    """
    dest = Path(dest)
    part = dest.with_name(dest.name + ".part")
    start = part.stat().st_size if part.exists() else 0
    response = _open(url, start, timeout_s)
    with response:
        status = getattr(response, "status", None) or response.getcode()
        total: int | None = None
        if status == 416:  # nothing left to send: check the partial file is the whole file
            size = re.search(r"/(\d+)$", response.headers.get("Content-Range", ""))
            if size is None or int(size[1]) != start:
                part.unlink(missing_ok=True)
                raise DownloadError(
                    f"cannot resume {url}: server rejected range {start}- "
                    "(partial file removed; run again)"
                )
            part.replace(dest)
            return dest
        if status == 206:
            match = _CONTENT_RANGE.match(response.headers.get("Content-Range", ""))
            if match is None or int(match[1]) != start:
                raise DownloadError(
                    f"cannot resume {url}: unexpected Content-Range "
                    f"{response.headers.get('Content-Range')!r}"
                )
            total = None if match[3] == "*" else int(match[3])
            mode, written = "ab", start
        else:  # 200: the server ignored the range (or there was none); start over
            length = response.headers.get("Content-Length")
            total = int(length) if length else None
            mode, written = "wb", 0
        try:
            with open(part, mode) as fh:
                while block := response.read(CHUNK):
                    fh.write(block)
                    written += len(block)
                    if progress is not None:
                        progress(written, total)
        except (OSError, http.client.HTTPException) as exc:  # timeouts, resets, short bodies
            raise DownloadError(
                f"download of {url} interrupted after {written} bytes ({exc}); run again to resume"
            ) from exc
    if total is not None and written != total:
        raise DownloadError(
            f"download of {url} incomplete: {written} of {total} bytes; run again to resume"
        )
    part.replace(dest)
    return dest


def quarantine(path: Path) -> Path:
    """Rename ``path`` to ``*.corrupt`` (a rerun downloads it again); returns the new path."""
    bad = path.with_name(path.name + ".corrupt")
    shutil.move(path, bad)
    return bad


def verify_or_record(
    path: Path,
    manifest: Path,
    *,
    url: str = "",
    check: Callable[[Path], None] | None = None,
) -> str:
    """Check ``path`` against ``manifest``, or add its digest when the manifest has no entry.

    ``check`` (e.g. "is a readable zip") runs before a new digest is recorded: a file that
    fails it is quarantined and its digest never enters the manifest, where it would make the
    broken file the one every later download is verified against.

    Returns the digest. Raises ChecksumError on a mismatch and DownloadError when ``check``
    fails (the file is renamed ``*.corrupt`` in both cases, so a rerun downloads it again).
    """
    entries = read_manifest(manifest)
    digest = sha256_file(path)
    expected = entries.get(path.name)
    if expected is None:
        if check is not None:
            try:
                check(path)
            except DownloadError as exc:
                bad = quarantine(path)
                raise DownloadError(
                    f"{exc}{f' (from {url})' if url else ''}; moved to {bad.name}, its checksum "
                    f"was not recorded: run again to download it afresh"
                ) from exc
        entries[path.name] = digest
        write_manifest(manifest, entries)
    elif expected != digest:
        bad = quarantine(path)
        raise ChecksumError(
            f"checksum mismatch for {path.name}{f' from {url}' if url else ''}: expected "
            f"{expected}, got {digest} (moved to {bad.name}; delete the manifest entry in "
            f"{manifest} if the upstream archive really changed)"
        )
    return digest
