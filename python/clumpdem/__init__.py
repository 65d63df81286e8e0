"""clumpdem from Python: discrete-element simulation of seeds as rigid clumps of spheres.

- :func:`repose` runs the hollow-cylinder angle-of-repose test and returns the object
  ``clumpdem repose --json`` prints.
- :func:`clump` fills a seed shape with spheres; :class:`Clump` is the model.
- :class:`Simulation` is the embedding API (domain, materials, seed types, parts with motions,
  factories, sensors), observed through NumPy arrays.
- :mod:`clumpdem.doe` fits designed experiments (effects, ANOVA).

Bad input raises ``ValueError`` with the message the command line prints, naming the field.
"""

from __future__ import annotations

import json
import os
from typing import Any, Mapping, Optional, Sequence, Union

from . import _clumpdem, doe
from ._clumpdem import COMMIT, Clump, Simulation, __version__

__all__ = ["repose", "repose_config", "clump", "Clump", "Simulation", "doe", "__version__", "COMMIT"]

PathOrConfig = Union[str, "os.PathLike[str]", Mapping[str, Any], None]


def _dotted(overrides: Mapping[str, Any]) -> dict:
    """Overrides as one dict of dotted keys (``seeds=20`` and ``**{"cylinder.lift_speed": 0.05}``)."""
    return {str(k): v for k, v in overrides.items()}


def repose(
    config: PathOrConfig = None,
    *,
    replicates: int = 1,
    threads: int = 2,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    **overrides: Any,
) -> dict:
    """Run the angle-of-repose test; returns the object ``clumpdem repose --json`` prints.

    ``config`` is a TOML file path or a dict with any subset of the fields
    ``clumpdem config repose`` prints; ``overrides`` set single fields by dotted path over it,
    e.g. ``repose("smoke.toml", seeds=20, **{"seed_seed.static_friction": 0.5})``.
    Replicate k runs seed ``seed + k``, ``threads`` at a time; ``out`` is the output folder of
    ``clumpdem repose --out``. The GIL is released while the piles are simulated; Ctrl-C stops
    the run and raises ``KeyboardInterrupt``.
    """
    text = _clumpdem.repose_json(
        _path_or_dict(config), _dotted(overrides), replicates, threads, _fspath(out)
    )
    return json.loads(text)


def repose_config(config: PathOrConfig = None, **overrides: Any) -> str:
    """The effective repose config as TOML (``clumpdem repose --print-config``), checked."""
    return _clumpdem.repose_config(_path_or_dict(config), _dotted(overrides))


def clump(
    dims_mm: Optional[Sequence[float]],
    spheres: int,
    shape: str = "peanut",
    *,
    density: Optional[float] = None,
    mass_g: Optional[float] = None,
    seed: int = 1,
    name: Optional[str] = None,
) -> Clump:
    """Fill a seed shape with exactly ``spheres`` spheres, as ``clumpdem clump`` does.

    ``dims_mm`` is the bounding box (L, B, W) in mm; ``shape`` is ``peanut``, ``ellipsoid`` or
    ``stl:FILE`` (coordinates in mm, ``dims_mm`` None). The mass comes from ``density``
    (kg/m^3; 1390, Table 1, when neither is given) or the measured ``mass_g`` of one seed (g).
    """
    dims = None if dims_mm is None else tuple(float(x) for x in dims_mm)
    if dims is not None and len(dims) != 3:
        raise ValueError(f"dims_mm: expected three numbers L, B, W in mm, got {len(dims)}")
    return _clumpdem.build_clump(dims, spheres, shape, density, mass_g, seed, name)


def _fspath(p: Optional[Union[str, "os.PathLike[str]"]]) -> Optional[str]:
    """A path as text, or None."""
    return None if p is None else os.fspath(p)


def _path_or_dict(config: PathOrConfig) -> Any:
    """A config argument as the native module takes it: a path as text, or a dict."""
    if config is None or isinstance(config, Mapping):
        return None if config is None else dict(config)
    return os.fspath(config)
