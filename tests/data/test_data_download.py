"""``panama.data``: downloads from a local HTTP server (127.0.0.1 only), resume, checksums."""

from __future__ import annotations

import io
import threading
import zipfile
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from panama.data import ChecksumError, DownloadError, download, download_movingai, sha256_file
from panama.data.__main__ import main as cli_main
from panama.data.fetch import read_manifest


def _zip(files: dict[str, str]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, text in files.items():
            zf.writestr(name, text)
    return buf.getvalue()


MAP = "type octile\nheight 2\nwidth 3\nmap\n...\n.@.\n"
SCEN = "version 1\n0\ttiny.map\t3\t2\t0\t0\t2\t1\t3\n"
ARCHIVES = {
    "mapf-map.zip": _zip({"mapf-map/tiny.map": MAP}),
    "mapf-scen-random.zip": _zip({"scen-random/tiny-random-1.scen": SCEN}),
    "mapf-scen-even.zip": _zip({"scen-even/tiny-even-1.scen": SCEN}),
    "big.bin": bytes(range(256)) * 400,
}


class _Server:
    """Serves ARCHIVES with Range support; ``truncate`` cuts the next body short."""

    def __init__(self) -> None:
        self.requests: list[tuple[str, str | None]] = []
        self.truncate: int | None = None
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args: object) -> None:
                pass

            def do_GET(self) -> None:
                name = self.path.rsplit("/", 1)[-1]
                rng = self.headers.get("Range")
                server.requests.append((name, rng))
                if name not in ARCHIVES:
                    self.send_error(404)
                    return
                body = ARCHIVES[name]
                start = int(rng.split("=")[1].rstrip("-")) if rng else 0
                self.send_response(206 if rng else 200)
                if rng:
                    self.send_header("Content-Range", f"bytes {start}-{len(body) - 1}/{len(body)}")
                self.send_header("Content-Length", str(len(body) - start))
                self.end_headers()
                chunk = body[start:]
                if server.truncate is not None:
                    chunk, server.truncate = chunk[: server.truncate], None
                self.wfile.write(chunk)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/mapf"
        self.thread = threading.Thread(target=self.httpd.serve_forever, args=(0.05,), daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture()
def server() -> Iterator[_Server]:
    srv = _Server()
    yield srv
    srv.close()


def test_download_movingai_fetches_records_and_extracts(server: _Server, tmp_path: Path):
    out = download_movingai(tmp_path, base_url=server.url)
    assert (tmp_path / "maps" / "tiny.map").read_text() == MAP  # top folder flattened
    assert (tmp_path / "scen" / "random" / "tiny-random-1.scen").is_file()
    assert out["even"] == tmp_path / "scen" / "even"
    manifest = read_manifest(tmp_path / "SHA256SUMS")
    assert set(manifest) == {"mapf-map.zip", "mapf-scen-random.zip", "mapf-scen-even.zip"}
    assert manifest["mapf-map.zip"] == sha256_file(tmp_path / "archives" / "mapf-map.zip")
    # A second run verifies the archives already present and downloads nothing.
    server.requests.clear()
    download_movingai(tmp_path, base_url=server.url)
    assert server.requests == []


def test_interrupted_download_resumes_with_range(server: _Server, tmp_path: Path):
    dest = tmp_path / "big.bin"
    server.truncate = 10_000
    with pytest.raises(DownloadError, match="run again to resume"):
        download(server.url + "/big.bin", dest)
    part = tmp_path / "big.bin.part"
    assert part.is_file() and not dest.exists()
    # A hand-made partial file: resuming must ask for the rest only.
    part.write_bytes(ARCHIVES["big.bin"][:12_345])
    download(server.url + "/big.bin", dest)
    assert dest.read_bytes() == ARCHIVES["big.bin"]
    assert not part.exists()
    assert server.requests[-1] == ("big.bin", "bytes=12345-")


def test_checksum_mismatch_is_an_error(server: _Server, tmp_path: Path):
    manifest = tmp_path / "SHA256SUMS"
    manifest.write_text(f"{'0' * 64}  mapf-map.zip\n")
    with pytest.raises(ChecksumError, match=r"checksum mismatch for mapf-map\.zip"):
        download_movingai(tmp_path, base_url=server.url, which=("maps",))
    assert (tmp_path / "archives" / "mapf-map.zip.corrupt").is_file()
    assert not (tmp_path / "maps").exists()


def test_offline_error_names_url_and_cause(tmp_path: Path, capsys: pytest.CaptureFixture):
    srv = _Server()
    url = srv.url
    srv.close()  # nothing listens on that port any more
    rc = cli_main(
        [
            "download",
            "movingai",
            "--dest",
            str(tmp_path),
            "--base-url",
            url,
            "--only",
            "maps",
            "--timeout",
            "5",
        ]
    )
    err = capsys.readouterr().err
    assert rc == 1
    assert f"{url}/mapf-map.zip" in err and "refused" in err.lower()


def test_http_error_is_reported(server: _Server, tmp_path: Path):
    with pytest.raises(DownloadError, match=r"missing\.zip: HTTP 404"):
        download(server.url + "/missing.zip", tmp_path / "missing.zip")


def test_corrupt_archive_is_not_recorded(
    server: _Server, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
):
    """An archive that is no zip (an HTML error page served with 200) must not become the
    reference checksum every later download is verified against."""
    monkeypatch.setitem(ARCHIVES, "mapf-map.zip", b"<html>rate limited</html>")
    with pytest.raises(DownloadError, match=r"mapf-map\.zip is not a valid zip"):
        download_movingai(tmp_path, base_url=server.url, which=("maps",))
    assert "mapf-map.zip" not in read_manifest(tmp_path / "SHA256SUMS")
    assert (tmp_path / "archives" / "mapf-map.zip.corrupt").is_file()
    assert not (tmp_path / "archives" / "mapf-map.zip").exists()
    monkeypatch.undo()  # the server has the real archive again: a rerun just works
    download_movingai(tmp_path, base_url=server.url, which=("maps",))
    assert (tmp_path / "maps" / "tiny.map").read_text() == MAP


def test_dest_that_is_a_file_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture):
    dest = tmp_path / "not-a-folder"
    dest.write_text("x")
    rc = cli_main(["download", "movingai", "--dest", str(dest), "--only", "maps"])
    err = capsys.readouterr().err
    assert rc == 1
    assert f"--dest {dest} is a file" in err and "Traceback" not in err
