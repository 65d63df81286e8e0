"""Designs of experiments: fit a design table (Plackett-Burman main effects; Box-Behnken or
central composite quadratic with ANOVA), as ``clumpdem doe fit --json`` does."""

from __future__ import annotations

import os
from typing import Any, Optional, Sequence, Union
import json

from . import _clumpdem

__all__ = ["fit"]


def _csv_text(data: Any) -> tuple:
    """The CSV text of ``data`` and its name in messages: a pandas DataFrame, a path, or an
    object with ``to_csv``."""
    if hasattr(data, "to_csv"):
        return data.to_csv(index=False), "DataFrame"
    path = os.fspath(data)
    try:
        with open(path, encoding="utf-8") as f:
            return f.read(), path
    except OSError as e:
        raise ValueError(f"data file {path}: {e.strerror or e}") from None


def fit(
    data: Union[str, "os.PathLike[str]", Any],
    design: str,
    *,
    response: Optional[str] = None,
    factors: Optional[Sequence[str]] = None,
) -> dict:
    """Fit a design table; returns the dict ``clumpdem doe fit --json`` prints.

    ``data`` is a CSV path or a pandas DataFrame: one row per run, factor columns in coded
    levels, an optional ``run`` column, the response last (or named by ``response``).
    ``design`` is ``pb``, ``bbd`` or ``ccd``. A screening fit has ``effects``; a response
    surface ``coefficients`` and ``anova``.
    """
    text, source = _csv_text(data)
    cols = None if factors is None else [str(f) for f in factors]
    return json.loads(_clumpdem.fit_json(text, source, design, response, cols))
