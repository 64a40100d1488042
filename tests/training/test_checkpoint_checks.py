"""Checkpoints with non-finite weights are refused on load, naming the tensors; a checkpoint
that cannot be written names its path and leaves no ``.tmp`` behind."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from panama.training import load_policy
from panama.training.checkpoint import (
    CheckpointError,
    CheckpointWriteError,
    load_checkpoint,
    save_atomic,
)

POLICY = Path(__file__).parent / "fixtures" / "format1-policy-no-marker.pt"


def _policy(tmp_path: Path, poison) -> Path:
    payload = torch.load(POLICY, weights_only=True)
    payload["model"] = {k: poison(k, v) for k, v in payload["model"].items()}
    return save_atomic(payload, tmp_path / "bad.pt")


def test_all_nan_weights_are_refused_naming_the_tensors(tmp_path: Path):
    path = _policy(tmp_path, lambda k, v: torch.full_like(v, float("nan"))
                   if v.is_floating_point() else v)
    with pytest.raises(CheckpointError) as err:
        load_policy(path)
    model = torch.load(POLICY, weights_only=True)["model"]
    names = [k for k, v in model.items() if v.is_floating_point()]
    first = ", ".join(f"model.{k} ({model[k].numel()} of {model[k].numel()} values)"
                      for k in names[:4])
    assert str(err.value) == (
        f"{path}: non-finite weights (NaN or inf) in {first} and {len(names) - 4} more: the "
        "run that wrote it diverged; load an earlier checkpoint (stage<k>.pt, or a copy of "
        "last.pt from before)")


def test_one_inf_value_is_enough(tmp_path: Path):
    target = next(k for k, v in torch.load(POLICY, weights_only=True)["model"].items()
                  if v.is_floating_point())

    def poison(k, v):
        if k == target:
            v = v.clone(memory_format=torch.contiguous_format)
            v.view(-1)[0] = float("inf")
        return v

    path = _policy(tmp_path, poison)
    with pytest.raises(CheckpointError, match=rf"non-finite weights \(NaN or inf\) in "
                                              rf"model\.{target} \(1 of \d+ values\): the run"):
        load_checkpoint(path)


def test_a_failed_write_names_the_path_and_leaves_no_tmp(tmp_path: Path, monkeypatch):
    path = tmp_path / "run" / "last.pt"
    save_atomic({"step": 1}, path)

    def disk_full(obj, f, *args, **kwargs):  # what torch.save does on a full disk
        Path(f).write_bytes(b"PK\x03\x04 partial")
        raise RuntimeError("[enforce fail at inline_container.cc:672] . unexpected pos 64 vs 0")

    monkeypatch.setattr(torch, "save", disk_full)
    with pytest.raises(CheckpointWriteError) as err:
        save_atomic({"step": 2}, path)
    assert str(err.value) == (
        f"cannot write checkpoint {path} (the previous file there is unchanged): RuntimeError: "
        "[enforce fail at inline_container.cc:672] . unexpected pos 64 vs 0 (is the disk full, "
        f"or the directory {path.parent} not writable?)")
    assert isinstance(err.value, OSError)
    assert sorted(p.name for p in path.parent.iterdir()) == ["last.pt"]
    monkeypatch.undo()
    assert torch.load(path, weights_only=True) == {"step": 1}


def test_a_run_dir_that_cannot_be_made_is_named(tmp_path: Path):
    blocker = tmp_path / "file"
    blocker.write_text("not a dir")
    with pytest.raises(CheckpointWriteError, match=rf"cannot write checkpoint {blocker}/last.pt: "
                                                   r"FileExistsError"):
        save_atomic({"step": 1}, blocker / "last.pt")
