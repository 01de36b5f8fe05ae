"""pytest plugin of scripts/test-sanitizers.sh (``-p asan_core``): imports
``flexjoint._core`` from the ASan + UBSan build ($FLEXJOINT_CORE_SO) before any test
module, so the tests run against the sanitized extension instead of the installed one.
The interpreter must have libasan preloaded (LD_PRELOAD), as the script does."""

from __future__ import annotations

import importlib.util
import os
import sys


def _load_sanitized_core() -> str:
    path = os.environ.get("FLEXJOINT_CORE_SO", "")
    if not os.path.isfile(path):
        raise SystemExit(
            f"asan_core: FLEXJOINT_CORE_SO: got {path!r}, expected the path of a built _core"
        )
    if "flexjoint._core" in sys.modules:
        raise SystemExit("asan_core: flexjoint._core was imported before the plugin")
    spec = importlib.util.spec_from_file_location("flexjoint._core", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["flexjoint._core"] = module
    spec.loader.exec_module(module)
    import flexjoint

    flexjoint._core = module  # type: ignore[attr-defined]
    from flexjoint import _core

    if _core.__file__ != path:
        raise SystemExit(f"asan_core: flexjoint._core is {_core.__file__}, expected {path}")
    return path


_PATH = _load_sanitized_core()


def pytest_report_header(config) -> str:
    return f"flexjoint._core (sanitized): {_PATH}"
