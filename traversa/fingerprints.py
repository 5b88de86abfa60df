"""The one fingerprint idiom: a short hash of what makes a result (a dataset, models, the
robot's own models), so that a file made with other parameters is refused."""

from __future__ import annotations

import hashlib
import json


def fingerprint(relevant) -> str:
    """16 hex digits of the SHA-256 of ``relevant`` as sorted-key JSON."""
    text = json.dumps(relevant, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
