"""panama.utils.lazy: one form of deferred import, for module attributes and registry entries."""

from __future__ import annotations

import subprocess
import sys

import pytest

from panama.utils.lazy import lazy_attributes, load


def test_load_resolves_module_colon_attribute():
    import json

    assert load("json:dumps") is json.dumps
    with pytest.raises(ValueError, match=r"package\.module:attribute"):
        load("json.dumps")


def test_lazy_attributes_imports_on_first_access_only():
    code = (
        "import sys\n"
        "from panama.utils.lazy import lazy_attributes\n"
        "get = lazy_attributes('m', 'email.mime.text:MIMEText')\n"
        "print('email.mime.text' in sys.modules)\n"
        "print(get('MIMEText').__name__, 'email.mime.text' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=60).stdout.splitlines()
    assert out == ["False", "MIMEText True"]


def test_lazy_attributes_raise_attribute_error_for_other_names():
    get = lazy_attributes("some.module", "json:dumps")
    with pytest.raises(AttributeError, match=r"'some\.module' has no attribute 'loads'"):
        get("loads")
