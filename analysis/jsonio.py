"""JSON output of the CLI: strict JSON (no NaN/Infinity literals), numpy scalars as numbers."""
from __future__ import annotations

import json
import math


def _clean(obj):
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):  # numpy scalar
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return "inf" if obj > 0 else ("-inf" if obj < 0 else None)
    return obj


def dumps(obj, indent: int = 2) -> str:
    """``json.dumps`` that writes +inf as the string ``"inf"`` and NaN as ``null``."""
    return json.dumps(_clean(obj), indent=indent, allow_nan=False)
