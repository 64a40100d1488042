"""The MovingAI MAPF benchmark archives: download, checksum, extract.

Layout after ``download_movingai(dest)`` (the one ``panama.maps.find_map_for`` understands)::

    dest/SHA256SUMS            sha256 of each archive (recorded on first download, then verified)
    dest/archives/*.zip        the archives as downloaded
    dest/maps/*.map            from mapf-map.zip
    dest/scen/random/*.scen    from mapf-scen-random.zip
    dest/scen/even/*.scen      from mapf-scen-even.zip
"""

from __future__ import annotations

import logging
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from panama.data.fetch import (
    MANIFEST_NAME,
    DownloadError,
    Progress,
    download,
    verify_or_record,
)

log = logging.getLogger(__name__)

MOVINGAI_BASE_URL = "https://movingai.com/benchmarks/mapf/"


@dataclass(frozen=True)
class Archive:
    """One benchmark archive and the folder (relative to ``dest``) it unpacks into."""

    name: str
    subdir: str


MOVINGAI_ARCHIVES: dict[str, Archive] = {
    "maps": Archive("mapf-map.zip", "maps"),
    "random": Archive("mapf-scen-random.zip", "scen/random"),
    "even": Archive("mapf-scen-even.zip", "scen/even"),
}


def _safe_members(zf: zipfile.ZipFile) -> list[tuple[zipfile.ZipInfo, PurePosixPath]]:
    """Members with their target paths; one common top folder is stripped; no '..' escapes."""
    files = [info for info in zf.infolist() if not info.is_dir()]
    paths = [PurePosixPath(info.filename) for info in files]
    for path in paths:
        if path.is_absolute() or ".." in path.parts:
            raise DownloadError(f"{zf.filename}: refusing unsafe member path {str(path)!r}")
    tops = {p.parts[0] for p in paths if len(p.parts) > 1}
    if len(tops) == 1 and all(len(p.parts) > 1 for p in paths):
        paths = [PurePosixPath(*p.parts[1:]) for p in paths]
    return list(zip(files, paths, strict=True))


def extract(archive: Path, target: Path) -> int:
    """Unpack ``archive`` into ``target`` (flattening a single top folder); returns #files."""
    target.mkdir(parents=True, exist_ok=True)
    try:
        with zipfile.ZipFile(archive) as zf:
            members = _safe_members(zf)
            for info, rel in members:
                out = target.joinpath(*rel.parts)
                out.parent.mkdir(parents=True, exist_ok=True)
                with zf.open(info) as src, open(out, "wb") as dst:
                    dst.write(src.read())
    except zipfile.BadZipFile as exc:
        raise DownloadError(f"{archive} is not a valid zip archive ({exc})") from exc
    return len(members)


def check_zip(archive: Path) -> None:
    """Raise DownloadError unless ``archive`` is a zip whose members all read back intact."""
    try:
        with zipfile.ZipFile(archive) as zf:
            bad = zf.testzip()
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise DownloadError(f"{archive} is not a valid zip archive ({exc})") from exc
    if bad is not None:
        raise DownloadError(f"{archive} is a damaged zip archive (member {bad!r} fails its CRC)")


def download_movingai(
    dest: str | Path,
    *,
    base_url: str = MOVINGAI_BASE_URL,
    which: tuple[str, ...] = ("maps", "random", "even"),
    manifest: str | Path | None = None,
    do_extract: bool = True,
    timeout_s: float = 60.0,
    progress: Progress | None = None,
) -> dict[str, Path]:
    """Fetch, checksum and unpack the MovingAI MAPF archives into ``dest``.

    Args:
        dest: destination folder (created).
        base_url: where the archives live; ``<base_url>/<archive name>`` is fetched.
        which: a subset of ``MOVINGAI_ARCHIVES`` keys.
        manifest: sha256 manifest to verify against / record into (default ``dest/SHA256SUMS``).
        do_extract: unpack each archive into its folder (see the module docstring).
        timeout_s: socket timeout per request.
        progress: optional callback ``(bytes, total)``.

    Returns:
        {key: extracted folder (or the archive when ``do_extract`` is False)}.

    Raises:
        DownloadError / ChecksumError with the URL and the cause.
    """
    unknown = sorted(set(which) - set(MOVINGAI_ARCHIVES))
    if unknown:
        raise ValueError(f"unknown archive(s) {unknown}; choose from {sorted(MOVINGAI_ARCHIVES)}")
    dest = Path(dest)
    if dest.exists() and not dest.is_dir():
        raise DownloadError(f"--dest {dest} is a file; give a folder (it is created if missing)")
    try:
        (dest / "archives").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DownloadError(f"cannot create {dest / 'archives'}: {exc.strerror}") from exc
    manifest_path = Path(manifest) if manifest is not None else dest / MANIFEST_NAME
    out: dict[str, Path] = {}
    for key in which:
        archive = MOVINGAI_ARCHIVES[key]
        url = base_url.rstrip("/") + "/" + archive.name
        local = dest / "archives" / archive.name
        if local.is_file():
            log.info("%s already present, verifying", local)
        else:
            log.info("downloading %s", url)
            download(url, local, timeout_s=timeout_s, progress=progress)
        verify_or_record(local, manifest_path, url=url, check=check_zip)
        if do_extract:
            n = extract(local, dest / archive.subdir)
            log.info("extracted %d files into %s", n, dest / archive.subdir)
            out[key] = dest / archive.subdir
        else:
            out[key] = local
    return out
