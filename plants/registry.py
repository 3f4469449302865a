"""The built-in plants: name -> parameter file, builder and a one-line description."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from arcsec.hints import did_you_mean
from arcsec.plants.ips.six_body import build_floated_pallet, build_gimbal_system
from arcsec.plants.ips.slewing_linear import build_slewing_linear
from arcsec.plants.ips.two_body import build_two_body
from arcsec.plants.leveling.pendulum import JOINTS, LEVELING_SCHEMA, Pendulum, build_leveling
from arcsec.plants.params import ParamError, ParamSet, load_params
from arcsec.plants.schema import SCHEMAS as _BASE_SCHEMAS
from arcsec.plants.second_order import SecondOrderModel

PARAMS_DIR = Path(__file__).parent / "params"
SCHEMAS = {**_BASE_SCHEMAS, **LEVELING_SCHEMA}


def _leveling(p: ParamSet, joint: str) -> SecondOrderModel:
    return build_leveling(Pendulum.from_params(p), joint)


@dataclass(frozen=True)
class PlantEntry:
    """A registered plant: its default parameter file and builder.

    Attributes
    ----------
    name : str
        Registry name (``"iog"``, ``"leveling-torque"``, ...).
    description : str
        One line for listings.
    params_file : pathlib.Path
        The built-in parameter file.
    builder : callable
        :class:`ParamSet` (SI values) -> :class:`SecondOrderModel` (SI: kg, kg*m^2, N/m,
        N*m/rad).
    """

    name: str
    description: str
    params_file: Path
    builder: Callable[[ParamSet], SecondOrderModel]


PLANTS: dict[str, PlantEntry] = {e.name: e for e in (
    PlantEntry("iog", "Inside-Out Gimbal, six-body pointing model (Table 2-1)",
               PARAMS_DIR / "iog.toml", build_gimbal_system),
    PlantEntry("sepb", "Standard Experiment Pointing Base, six-body model (Table 2-2)",
               PARAMS_DIR / "sepb.toml", build_gimbal_system),
    PlantEntry("fp", "Floated Pallet, orbiter + two-body pallet on 0.1 Hz suspension "
               "(Table 2-3)", PARAMS_DIR / "fp.toml", build_floated_pallet),
    PlantEntry("iog-two-body", "IOG two-body stability model at 90 deg look angle "
               "(Table 3-1)", PARAMS_DIR / "iog_two_body.toml", build_two_body),
    PlantEntry("iog-slewing", "IOG three-body slewing model, linearised, baseline telescope "
               "(Table 2-5)", PARAMS_DIR / "iog_slewing.toml", build_slewing_linear),
    PlantEntry("iog-slewing-light", "IOG three-body slewing model, linearised, slewing "
               "telescope (Tables 2-5, 5-1)", PARAMS_DIR / "iog_slewing.toml",
               partial(build_slewing_linear, telescope="slewing")),
    *(PlantEntry(f"leveling-{joint}", "Balloon-shroud-gondola-capsule pendulum, "
                 f"{joint.replace('_', ' ')} joint (seed 001)", PARAMS_DIR / "leveling.toml",
                 partial(_leveling, joint=joint)) for joint in JOINTS),
)}


#: Parameter files that replace the built-in file of the same kind (``--params``).
_REPLACEMENTS: dict[str, Path] = {}


def kind_of(name: str) -> str:
    """The parameter-file kind of a registered plant or shared parameter set.

    Parameters
    ----------
    name : str
        A registered plant (``iog``) or shared parameter set (``calibration``).

    Returns
    -------
    str
        The ``meta.kind`` of its built-in parameter file (``ips-iog``).
    """
    path = SHARED_PARAMS[name] if name in SHARED_PARAMS else get_entry(name).params_file
    return load_params(path, SCHEMAS).kind


@contextmanager
def replacing_params(path: str | Path, expected_kinds: tuple[str, ...] | None = None):
    """Within the block, plants whose built-in file has the kind of ``path`` read ``path``.

    This is how ``arcsec run STUDY --params FILE`` runs a study on a user's file;
    the file is validated on entry, and refused (:class:`ParamError`) when its
    kind is not one of ``expected_kinds`` (if given).

    Parameters
    ----------
    path : str or pathlib.Path
        The replacing parameter file; a :class:`ParamError` from :func:`load_params` is
        raised on entry when it is invalid.
    expected_kinds : tuple of str, optional
        The kinds accepted; another kind raises :class:`ParamError` naming both.

    Yields
    ------
    str
        The kind of the file.

    Raises
    ------
    ParamError
        The file is invalid or its kind is not one of ``expected_kinds``.
    """
    kind = load_params(path, SCHEMAS).kind
    if expected_kinds is not None and kind not in expected_kinds:
        raise ParamError(str(path), "meta.kind", f"a '{kind}' file where "
                         f"{' or '.join(repr(k) for k in expected_kinds)} is expected")
    previous = _REPLACEMENTS.get(kind)
    _REPLACEMENTS[kind] = Path(path)
    try:
        yield kind
    finally:
        if previous is None:
            del _REPLACEMENTS[kind]
        else:
            _REPLACEMENTS[kind] = previous


@contextmanager
def replacing_each(paths, expected_kinds: tuple[str, ...] | None = None):
    """:func:`replacing_params` for several files, at most one of each kind.

    Parameters
    ----------
    paths : iterable of str or pathlib.Path, or None
        The replacing parameter files.
    expected_kinds : tuple of str, optional
        The kinds accepted (any when None).

    Yields
    ------
    dict
        ``{kind: path}`` of the files in force.

    Raises
    ------
    ParamError
        A file is invalid, of a kind not expected, or a second file of one kind.
    """
    from contextlib import ExitStack

    with ExitStack() as stack:
        kinds: dict[str, str] = {}
        for path in paths or ():
            kind = stack.enter_context(replacing_params(path, expected_kinds))
            if kind in kinds:
                raise ParamError(str(path), "meta.kind", f"a second '{kind}' file (the first is "
                                 f"{kinds[kind]}); give --params once per kind")
            kinds[kind] = str(path)
        yield kinds


def replacement_files() -> dict[str, Path]:
    """The parameter files currently replacing built-in ones, by kind.

    Returns
    -------
    dict of str to pathlib.Path
        Kind -> replacing file (a copy).
    """
    return dict(_REPLACEMENTS)


def _default_file(entry: PlantEntry) -> Path:
    for path in _REPLACEMENTS.values():
        if load_params(path, SCHEMAS).kind == load_params(entry.params_file, SCHEMAS).kind:
            return path
    return entry.params_file


def plant_params(name: str, params_file: str | Path | None = None,
                 overrides: Mapping[str, str] | None = None) -> ParamSet:
    """Load (and override) the parameters of a registered plant.

    Parameters
    ----------
    name : str
        Registered plant name (a key of :data:`PLANTS`).
    params_file : str or pathlib.Path, optional
        File to read instead of the plant's default (its built-in file or the
        :func:`replacing_params` replacement of its kind).
    overrides : mapping of str to str, optional
        Dotted key -> quantity text, as :meth:`arcsec.plants.params.ParamSet.with_overrides`.

    Returns
    -------
    ParamSet
        The validated parameters (SI values).

    Raises
    ------
    ParamError
        If the file does not validate or its kind does not fit the plant.
    KeyError
        If ``name`` is not registered (from :func:`get_entry`).
    """
    entry = get_entry(name)
    p = load_params(params_file or _default_file(entry), SCHEMAS)
    expected = load_params(entry.params_file, SCHEMAS).kind
    if p.kind != expected:
        raise ParamError(p.path, "meta.kind", f"kind '{p.kind}' does not fit plant '{name}'",
                         f"a file of kind '{expected}'")
    return p.with_overrides(overrides) if overrides else p


def build_plant(name: str, params_file: str | Path | None = None,
                overrides: Mapping[str, str] | None = None) -> SecondOrderModel:
    """Build a registered plant from its (or the given) parameter file with overrides.

    Parameters
    ----------
    name, params_file, overrides
        As :func:`plant_params`.

    Returns
    -------
    SecondOrderModel
        The plant's M, D, K model (SI: kg, kg*m^2, N*s/m, N/m, N*m/rad).
    """
    return get_entry(name).builder(plant_params(name, params_file, overrides))


#: Parameter files that belong to no single plant.
SHARED_PARAMS: dict[str, Path] = {"calibration": PARAMS_DIR / "calibration.toml"}


def shared_params(name: str, overrides: Mapping[str, str] | None = None) -> ParamSet:
    """Load a shared parameter file (e.g. ``calibration``) with optional overrides.

    Parameters
    ----------
    name : str
        A key of :data:`SHARED_PARAMS`.
    overrides : mapping of str to str, optional
        Dotted key -> quantity text, as :meth:`arcsec.plants.params.ParamSet.with_overrides`.

    Returns
    -------
    ParamSet
        The validated parameters (SI values), from the replacement of its kind if any.

    Raises
    ------
    KeyError
        If ``name`` is not a shared parameter set.
    """
    if name not in SHARED_PARAMS:
        raise KeyError(f"unknown parameter set '{name}' (have: {', '.join(SHARED_PARAMS)})")
    default = SHARED_PARAMS[name]
    path = _REPLACEMENTS.get(load_params(default, SCHEMAS).kind, default)
    p = load_params(path, SCHEMAS)
    return p.with_overrides(overrides) if overrides else p


def get_entry(name: str) -> PlantEntry:
    """The registry entry of a plant.

    Parameters
    ----------
    name : str
        Registered plant name.

    Returns
    -------
    PlantEntry
        Its entry in :data:`PLANTS`.

    Raises
    ------
    KeyError
        If ``name`` is not registered (the message suggests close names).
    """
    if name not in PLANTS:
        raise KeyError(f"unknown plant '{name}'{did_you_mean(name, PLANTS)} "
                       f"(have: {', '.join(PLANTS)})")
    return PLANTS[name]


def param_files_in_use() -> dict[str, Path]:
    """The parameter file each kind is read from now: built-in, or its ``--params`` replacement.

    Returns
    -------
    dict of str to pathlib.Path
        Kind -> file, over every plant's and shared file.
    """
    files = {}
    for path in sorted({e.params_file for e in PLANTS.values()} | set(SHARED_PARAMS.values())):
        kind = load_params(path, SCHEMAS).kind
        files[kind] = _REPLACEMENTS.get(kind, path)
    return files


def replacement_key() -> tuple[tuple[str, str], ...]:
    """The ``--params`` replacement files in use as a hashable cache key.

    Returns
    -------
    tuple of (str, str)
        ``(kind, path)`` pairs, sorted by kind; empty when every built-in file is in use.
    """
    return tuple(sorted((k, str(v)) for k, v in _REPLACEMENTS.items()))
