"""``python -m panama.data download movingai --dest DIR [--base-url URL] [--only maps,random]``."""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence

from panama.data.fetch import DownloadError
from panama.data.movingai import MOVINGAI_ARCHIVES, MOVINGAI_BASE_URL, download_movingai


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m panama.data", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    dl = sub.add_parser("download", help="fetch a benchmark data set")
    dl.add_argument("dataset", choices=["movingai"])
    dl.add_argument("--dest", required=True, help="destination folder")
    dl.add_argument(
        "--base-url",
        default=MOVINGAI_BASE_URL,
        help=f"where the archives live (default {MOVINGAI_BASE_URL})",
    )
    dl.add_argument(
        "--only",
        default=",".join(MOVINGAI_ARCHIVES),
        help=f"comma-separated subset of {','.join(MOVINGAI_ARCHIVES)}",
    )
    dl.add_argument(
        "--manifest",
        default=None,
        help="sha256 manifest to verify against (default DEST/SHA256SUMS; "
        "entries missing from it are recorded)",
    )
    dl.add_argument("--no-extract", action="store_true", help="keep the zips, do not unpack")
    dl.add_argument("--timeout", type=float, default=60.0, help="socket timeout in seconds")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    which = tuple(k.strip() for k in args.only.split(",") if k.strip())
    try:
        out = download_movingai(
            args.dest,
            base_url=args.base_url,
            which=which,
            manifest=args.manifest,
            do_extract=not args.no_extract,
            timeout_s=args.timeout,
        )
    except (DownloadError, ValueError, OSError) as exc:  # OSError: an unwritable --dest
        print(f"error: {exc}", file=sys.stderr)
        return 1
    for key, path in out.items():
        print(f"{key}: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
