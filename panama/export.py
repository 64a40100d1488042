"""``python -m panama.export POLICY --onnx FILE``: the ONNX export command (a thin entry point;
the code and its options are :mod:`panama.deploy.export`'s)."""

from __future__ import annotations

from panama.deploy.export import main

if __name__ == "__main__":
    main()
