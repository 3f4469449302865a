"""Study: payload sensitivity of the three IPS options over a sampled telescope family.

Seed 000 section 6 (L3669-3738, Tables 6-3 to 6-5): the IOG's main shortcoming
is extreme payload sensitivity, the SEPB is less payload-sensitive, and the
Floated Pallet is essentially payload-insensitive. The seed argues this from
a handful of runs; this study samples telescope families instead. Each
option carries the same Latin-hypercube sample of telescopes (mass, RMS
extents, CM offset from the gimbal point, carrying-interface frequency, look
angle; :mod:`studies.payload_family`), its loop redesigned for each one (IOG
2 Hz, gyros on the telescope; SEPB 1 Hz, gyros on the inner gimbal; FP 1 Hz
pallet loop), and records stability, disk margin, peak crew-motion error and
the interface frequency for neutral stability (:mod:`studies.payload_metrics`).

The sweep runs in chunks (:mod:`studies.sweep_exec`): on a local process pool
by default, on a Dask cluster with ``executor=dask`` and ``scheduler=ADDRESS``;
every chunk is stored as it finishes, so a rerun resumes, and the merged
labelled results are written as netCDF (``results.nc`` in the store).

The seed's verdict becomes a statistic: the *spread* of an option is the
ratio of the 90th to the 10th percentile of the peak error over the family,
an unstable payload counting as an infinite error. "Extremely sensitive"
reads as a spread of at least 10 (an order of magnitude), "insensitive" as a
spread of at most 2.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd
import xarray as xr

from arcsec.plants.ips.payload_family import OPTIONS, FactorRange, PayloadFamily
from arcsec.plants.registry import plant_params
from arcsec.studies.framework import cache
from arcsec.studies.framework.base import (
    DEVIATES,
    REPRODUCED,
    SeedComparison,
    StudyResult,
    config_dict,
)
from arcsec.studies.framework.figures import plt
from arcsec.studies.framework.sweep_exec import load_chunk, make_chunks, run_chunks
from arcsec.studies.ips.payload_metrics import OptionModel, PayloadChunk, evaluate_chunk

NAME = "payload-sensitivity"
TITLE = "Payload sensitivity of the IOG, SEPB and Floated Pallet over sampled telescopes"
REPRODUCES = ("seed000:section 6", "seed000:Table 6-3", "seed000:Table 6-4",
              "seed000:Table 6-5")
#: Spread (P90/P10 of peak error) at or above which an option is extremely payload-sensitive.
EXTREME_SPREAD = 10.0
#: Spread at or below which an option is payload-insensitive.
INSENSITIVE_SPREAD = 2.0
#: Config fields that say how to run the sweep, not what it computes.
EXECUTION_FIELDS = ("executor", "scheduler", "workers", "store_dir")
LABELS = {"iog": "IOG", "sepb": "SEPB", "fp": "FP"}
#: The seed's neutral-stability interface frequency for the nominal telescope, per option.
SEED_NEUTRAL = {"iog": "H12, gyros on the telescope: 2.85 Hz",
                "sepb": "H13, gyros on the gimbal: 0.5 Hz"}


@dataclass(frozen=True)
class Config:
    """Sample size and seed, execution, loop bandwidths (Hz) and factor ranges.

    Ranges are (low, high): mass (kg) and RMS extents (m) log-uniform, CM
    offset from the gimbal point along the optical axis per option (m),
    carrying-interface frequency (Hz, log-uniform), look angle (deg).
    ``workers = 0`` means one per core; ``store_dir = ""`` a directory under
    the cache named by the sweep's settings and the code.
    """

    n_per_option: int = 300
    seed: int = 0
    chunk_size: int = 10
    executor: Literal["local", "dask", "serial"] = "local"
    scheduler: str = ""
    workers: int = 0
    store_dir: str = ""
    iog_bandwidth_hz: float = 2.0
    sepb_bandwidth_hz: float = 1.0
    fp_bandwidth_hz: float = 1.0
    mass_kg: tuple[float, float] = (500.0, 5000.0)
    extent_m: tuple[float, float] = (0.3, 1.2)
    iog_offset_m: tuple[float, float] = (1.0, 3.0)
    sepb_offset_m: tuple[float, float] = (0.005, 0.1)
    fp_offset_m: tuple[float, float] = (1.0, 3.0)
    interface_hz: tuple[float, float] = (2.0, 20.0)
    look_angle_deg: tuple[float, float] = (0.0, 90.0)
    neutral_search_hz: tuple[float, float] = (0.2, 100.0)
    requirement_arcsec: float = 1.0


def family(config: Config) -> PayloadFamily:
    """The telescope family of ``config``."""
    return PayloadFamily(
        FactorRange(*config.mass_kg, log=True), FactorRange(*config.extent_m, log=True),
        {o: FactorRange(*getattr(config, f"{o}_offset_m")) for o in OPTIONS},
        FactorRange(*config.interface_hz, log=True), FactorRange(*config.look_angle_deg))


def sweep_chunks(config: Config):
    """The sweep's chunks: option by option, ``chunk_size`` consecutive payloads each."""
    fam = family(config)
    unit = fam.unit_sample(config.n_per_option, config.seed)
    works = []
    for option in OPTIONS:
        model = OptionModel.load(option, getattr(config, f"{option}_bandwidth_hz"),
                                 tuple(config.neutral_search_hz))
        values = fam.physical(option, unit)
        works += [PayloadChunk(model, start, values[start:start + config.chunk_size])
                  for start in range(0, config.n_per_option, config.chunk_size)]
    return make_chunks(works, config.seed)


def store_dir(config: Config) -> Path:
    """Where the chunks go: ``config.store_dir``, or a cache directory for these settings."""
    if config.store_dir:
        return Path(config.store_dir)
    settings = {k: v for k, v in asdict(config).items() if k not in EXECUTION_FIELDS}
    key = hashlib.sha256((json.dumps(settings, sort_keys=True)
                          + cache.code_and_params_digest()).encode()).hexdigest()[:16]
    return cache.cache_dir() / "sweeps" / f"{NAME}-{key}"


def assemble(paths) -> xr.Dataset:
    """One ``(option, payload)`` dataset from chunk files in chunk order."""
    by_option: dict[str, list] = {}
    for path in paths:
        ds = load_chunk(path)
        by_option.setdefault(str(ds.option.values[0]), []).append(ds)
    merged = xr.concat([xr.concat(parts, "payload", join="exact")
                        for parts in by_option.values()], "option", join="exact")
    return merged.drop_encoding()


def sweep(config: Config) -> xr.Dataset:
    """Run (or resume) the sweep; the merged dataset, also written to ``results.nc``."""
    from arcsec.studies.framework.io import atomic_write

    root = store_dir(config)
    paths = run_chunks(evaluate_chunk, sweep_chunks(config), executor=config.executor,
                       scheduler=config.scheduler or None, workers=config.workers or None,
                       store_dir=root, identity=cache.code_and_params_digest())
    ds = assemble(paths)
    ds.attrs.update({"title": TITLE, "seed": config.seed,
                     "unstable": "peak_arcsec = inf and disk_margin = 0 for unstable loops",
                     "neutral_hz": "NaN: stable down to the search floor; inf: unstable at "
                                   "the top of the search range"})
    atomic_write(root / "results.nc", bytes(ds.to_netcdf(engine="scipy")))
    return ds


def payload_table(ds) -> pd.DataFrame:
    """One row per (option, payload): factors, principal and transverse inertia, metrics."""
    frame = ds.drop_vars(["inertia_kgm2", "axis"]).to_dataframe().reset_index()
    J = ds.inertia_kgm2.transpose("option", "payload", "axis").values.reshape(-1, 3)
    for i, axis in enumerate("xyz"):
        frame[f"J{axis}_kgm2"] = J[:, i]
    frame["transverse_inertia_kgm2"] = (J[:, 0] + J[:, 1]) / 2
    return frame


def _quantile(values: np.ndarray, q: float) -> float:
    """Order-statistic quantile (no interpolation, so an infinite error stays infinite)."""
    return float(np.quantile(values, q, method="inverted_cdf"))


def spread(peaks: np.ndarray) -> float:
    """P90/P10 of peak errors (unstable = inf): the payload-sensitivity statistic."""
    return _quantile(peaks, 0.9) / _quantile(peaks, 0.1)


def summary_table(frame: pd.DataFrame, requirement: float) -> pd.DataFrame:
    """Per option: stability, the fraction meeting ``requirement`` (arcsec), error
    percentiles and spread, disk margins and the neutral-stiffness frequencies (Hz)."""
    rows = []
    for option in OPTIONS:
        f = frame[frame.option == option]
        stable = f[f.stable]
        needs = f.neutral_hz.notna()
        rows.append({
            "option": LABELS[option], "payloads": len(f), "stable_fraction": f.stable.mean(),
            "meets_requirement_fraction": (f.peak_arcsec <= requirement).mean(),
            "peak_p10_arcsec": _quantile(f.peak_arcsec, 0.1),
            "peak_median_arcsec": _quantile(f.peak_arcsec, 0.5),
            "peak_p90_arcsec": _quantile(f.peak_arcsec, 0.9),
            "spread_p90_p10": spread(f.peak_arcsec.to_numpy()),
            "spread_stable_only": spread(stable.peak_arcsec.to_numpy()) if len(stable) else np.nan,
            "disk_margin_min": stable.disk_margin.min() if len(stable) else np.nan,
            "disk_margin_median": stable.disk_margin.median() if len(stable) else np.nan,
            "needs_stiffness_fraction": needs.mean(),
            "neutral_median_hz": f.neutral_hz[needs].median() if needs.any() else np.nan,
            "neutral_max_hz": f.neutral_hz[needs].max() if needs.any() else np.nan})
    return pd.DataFrame(rows)


def worst_table(frame: pd.DataFrame, per_option: int = 3) -> pd.DataFrame:
    """The payloads with the largest peak error (least stable first among unstable ones)."""
    columns = ["option", "payload", "mass_kg", "Jx_kgm2", "Jy_kgm2", "Jz_kgm2", "cm_offset_m",
               "interface_hz", "look_angle_deg", "stable", "abscissa_per_s", "disk_margin",
               "peak_arcsec", "neutral_hz"]
    parts = [frame[frame.option == o].sort_values(["peak_arcsec", "abscissa_per_s"],
                                                 ascending=False, kind="stable").head(per_option)
             for o in OPTIONS]
    return pd.concat(parts)[columns].replace({"option": LABELS}).reset_index(drop=True)


DRIVERS = ("mass_kg", "transverse_inertia_kgm2", "cm_offset_m", "interface_hz",
           "look_angle_deg")


def driver_table(frame: pd.DataFrame) -> pd.DataFrame:
    """Spearman rank correlation of peak error (unstable = largest) with each payload factor."""
    rows = []
    for option in OPTIONS:
        f = frame[frame.option == option]
        ranks = f[list(DRIVERS) + ["peak_arcsec"]].rank()
        corr = ranks.corr().loc[list(DRIVERS), "peak_arcsec"]
        rows.append({"option": LABELS[option], **corr.to_dict()})
    return pd.DataFrame(rows)


def error_maps(frame: pd.DataFrame, requirement: float):
    """Peak error (colour, log) against transverse inertia and CM offset, one panel per option.

    Unstable payloads are red crosses.
    """
    from matplotlib.colors import LogNorm
    from matplotlib.ticker import NullFormatter

    fig, axes = plt.subplots(1, len(OPTIONS), figsize=(10.5, 3.8), layout="constrained")
    finite = frame.peak_arcsec[np.isfinite(frame.peak_arcsec)]
    norm = LogNorm(vmin=min(finite.min(), requirement), vmax=max(finite.max(), requirement))
    for ax, option in zip(axes, OPTIONS, strict=True):
        f = frame[frame.option == option]
        ok, bad = f[f.stable], f[~f.stable]
        points = ax.scatter(ok.transverse_inertia_kgm2, ok.cm_offset_m, c=ok.peak_arcsec,
                            norm=norm, s=12, cmap="viridis")
        ax.scatter(bad.transverse_inertia_kgm2, bad.cm_offset_m, marker="x", s=14, color="C3")
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("transverse inertia (kg*m^2)")
        ax.set_title(f"{LABELS[option]}: {len(bad)} of {len(f)} unstable (x)", fontsize=9)
    axes[0].set_ylabel("CM offset from gimbal point (m)")
    fig.colorbar(points, ax=list(axes), label="peak LOS error (arcsec)")
    fig.suptitle("Peak crew-motion error over the telescope family", fontsize=10)
    return fig


def error_distribution(frame: pd.DataFrame, requirement: float):
    """Empirical distribution of the peak error per option (unstable payloads off the right)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for option in OPTIONS:
        peaks = np.sort(frame.peak_arcsec[frame.option == option].to_numpy())
        ax.step(peaks, np.arange(1, peaks.size + 1) / peaks.size, where="post",
                label=f"{LABELS[option]} (spread {spread(peaks):.3g})")
    ax.axvline(requirement, color="k", ls="--", lw=1, label=f"requirement {requirement:g}")
    ax.set_xscale("log")
    ax.set_xlabel("peak LOS error (arcsec)")
    ax.set_ylabel("fraction of payloads")
    ax.set_title("Peak error distribution over the telescope family", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def _top_driver(drivers: pd.DataFrame, option: str) -> str:
    """The factor whose rank correlation with the peak error of ``option`` is largest."""
    row = drivers.set_index("option").loc[option]
    name = row.abs().idxmax()
    return f"{name} (Spearman {row[name]:+.2f})"


def _verdicts(summary: pd.DataFrame, drivers: pd.DataFrame) -> list[SeedComparison]:
    """The seed's verdict as three checks on the spreads; a failed one names the main driver."""
    s = dict(zip(summary.option, summary.spread_p90_p10, strict=True))
    numbers = ", ".join(f"{k} {v:.3g}" for k, v in s.items())
    checks = [  # item, holds, source, the option whose driver explains a deviation
        ("IOG extremely payload-sensitive: spread >= 10 (1 = yes)", s["IOG"] >= EXTREME_SPREAD,
         "L3669-3738, Table 6-3", "IOG"),
        ("FP payload-insensitive: spread <= 2 (1 = yes)", s["FP"] <= INSENSITIVE_SPREAD,
         "L3446-3448, L3669-3738, Table 6-5", "FP"),
        ("Sensitivity order IOG > SEPB > FP by spread (1 = yes)",
         s["IOG"] > s["SEPB"] > s["FP"], "L3669-3738, Table 6-4", "SEPB"),
    ]
    return [SeedComparison(item, 1.0, float(holds), "-", 0.0, source,
                           f"spread P90/P10 of peak error: {numbers}" + (
                               "" if holds else f"; the {option} error follows "
                               f"{_top_driver(drivers, option)} most"),
                           status=REPRODUCED if holds else DEVIATES)
            for item, holds, source, option in checks]


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    frame = payload_table(sweep(config))
    summary = summary_table(frame, config.requirement_arcsec)
    req = f"{config.requirement_arcsec:g} arcsec"
    result.add_table("summary", f"Per option over {config.n_per_option} sampled telescopes: "
                     f"fraction stable and meeting {req}; peak error percentiles (arcsec, "
                     "unstable = inf); spread P90/P10 (-); disk margin (-); fraction needing "
                     "a carrying-interface stiffness for stability and its neutral frequency "
                     "(Hz)", summary)
    result.add_table("worst", "Worst payloads per option: mass (kg), principal inertias "
                     "(kg*m^2), CM offset (m), interface frequency (Hz), look angle (deg), "
                     "closed-loop abscissa (1/s), disk margin (-), peak error (arcsec), neutral "
                     "frequency (Hz)", worst_table(frame))
    drivers = driver_table(frame)
    result.add_table("drivers", "Spearman rank correlation (-) of peak error with each payload "
                     "factor, per option (unstable payloads rank highest)", drivers)
    result.figures["error_maps"] = error_maps(frame, config.requirement_arcsec)
    result.figures["error_distribution"] = error_distribution(frame, config.requirement_arcsec)
    result.comparisons.extend(_verdicts(summary, drivers))
    result.notes.append(
        f"Spread = P90/P10 of the peak crew-motion error over the family, unstable payloads "
        f"counted as infinite error; extremely sensitive >= {EXTREME_SPREAD:g}, insensitive "
        f"<= {INSENSITIVE_SPREAD:g}. Latin hypercube, seed {config.seed}; the same unit "
        "sample for every option.")
    for option in OPTIONS:
        neutral = frame.neutral_hz[(frame.option == option) & frame.neutral_hz.notna()]
        finite = neutral[np.isfinite(neutral)]
        if len(finite):
            result.notes.append(
                f"{LABELS[option]}: {len(neutral)} of {config.n_per_option} payloads need a "
                f"carrying-interface frequency for stability, {len(neutral) - len(finite)} of "
                f"them more than {config.neutral_search_hz[1]:g} Hz; P10-P90 of the others "
                f"{_quantile(finite, 0.1):.3g}-{_quantile(finite, 0.9):.3g} Hz (seed, nominal "
                f"telescope, {SEED_NEUTRAL.get(option, 'not stated')}).")
    structure_kg = plant_params("fp")["mass.m3"] - plant_params("iog")["mass.m6"]
    result.notes.append(f"FP: the telescope is a rigid part of pallet body 3 (locked "
                        f"positioning gimbals), so its sampled interface is the 2-3 pallet "
                        f"interface; the rest of body 3 (Table 2-3 less the seed's telescope) "
                        f"is {structure_kg:.0f} kg, so heavy telescopes dominate the body whose "
                        f"line of sight is held; products of inertia from the look angle are "
                        f"dropped.")
    result.notes.append(f"Labelled results (netCDF): {store_dir(config) / 'results.nc'}")
    return result
