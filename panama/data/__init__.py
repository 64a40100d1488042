"""Benchmark data: ``python -m panama.data download movingai --dest DIR``.

The only module in panama that touches the network, and only when asked to.
"""

from panama.data.fetch import ChecksumError, DownloadError, download, sha256_file
from panama.data.movingai import MOVINGAI_ARCHIVES, MOVINGAI_BASE_URL, download_movingai, extract

__all__ = [
    "MOVINGAI_ARCHIVES",
    "MOVINGAI_BASE_URL",
    "ChecksumError",
    "DownloadError",
    "download",
    "download_movingai",
    "extract",
    "sha256_file",
]
