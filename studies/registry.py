"""All registered studies, by name. Each is a module with the shape of :mod:`studies.base`."""

from __future__ import annotations

from types import ModuleType

from arcsec.studies.ips import (
    calibration,
    calibration_validation,
    crew_spectrum,
    flex_codesign,
    flex_single_axis,
    flex_table_4_1,
    fp_pointing,
    friction_wire,
    gain_functions,
    iog_look_angle,
    iog_moment_arm,
    iog_six_body_stability,
    iog_slewing,
    iog_suspension,
    iog_two_body,
    ips_trade,
    ocr_readings,
    payload_sensitivity,
    plant_checks,
    pointing_budget,
    sampling_quantisation,
    sensor_noise,
    sepb_cm_offset,
)
from arcsec.studies.leveling import leveling
from arcsec.studies.spinup import spinup_errors

#: In run order: a study that reads others (DEPENDS) comes after them.
STUDIES: dict[str, ModuleType] = {m.NAME: m for m in (
    plant_checks, gain_functions, crew_spectrum, calibration, iog_look_angle,
    iog_suspension, iog_moment_arm, iog_two_body, iog_six_body_stability, sepb_cm_offset,
    fp_pointing, flex_single_axis, flex_table_4_1, flex_codesign, iog_slewing, leveling,
    spinup_errors, payload_sensitivity, sensor_noise, sampling_quantisation, friction_wire,
    pointing_budget, calibration_validation, ocr_readings, ips_trade)}
