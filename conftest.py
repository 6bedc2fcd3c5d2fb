"""Test session set-up: a kernel cache of the session's own (never the user's)."""

from __future__ import annotations

import os
import tempfile

_CACHE = tempfile.mkdtemp(prefix="symbio-test-cache-")
os.chmod(_CACHE, 0o700)
os.environ.setdefault("SYMBIO_CACHE", _CACHE)
