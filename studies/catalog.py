"""Names and titles of the registered studies, readable without importing any study.

``arcsec run --help`` and ``arcsec report --studies`` need the names (and the
help the titles) before anything heavy is imported; importing every study
module loads the numerical stack and takes seconds. :data:`TITLES` lists them
in the registry's run order; a test checks it against :mod:`arcsec.studies.registry`
(each module's ``NAME`` and ``TITLE``).
"""

from __future__ import annotations

TITLES: dict[str, str] = {
    "plant-checks": "Assembled plants against the seed's closed forms and bookkeeping",
    "gain-functions": "Gain functions K_R = 4.74 J f, K_P = 8.41 J f^2, K_I = 6.64 J f^3 "
                      "(Table 2-4)",
    "crew-spectrum": "Crew-motion disturbance profile and spectrum (Figs 3-1, 3-3)",
    "calibration": "Calibration of the lost crew-force amplitude and sensor/actuator dynamics",
    "iog-look-angle": "IOG pointing error against look angle, 2 Hz loop (Fig 3-2)",
    "iog-suspension": "IOG error against suspension stiffness; coincident hinge, CE and CM "
                      "(Fig 3-4)",
    "iog-moment-arm": "IOG error against moment arm and bandwidth, 1/20 suspension, 65 deg "
                      "(Figs 3-5, 3-6)",
    "iog-two-body-stability": "IOG two-body stability model at 90 deg look angle "
                              "(section 3.1.4)",
    "iog-six-body-90": "Six-body IOG stability at 90 deg look angle, nominal suspension (H8)",
    "sepb-cm-offset": "SEPB error against telescope CM offset, 1 and 2 Hz loops (Fig 3-8)",
    "fp-pointing": "Floated Pallet error against bandwidth, suspension damping and frequency "
                   "(Figs 3-9 to 3-11)",
    "flex-single-axis": "Single-axis flexible interface: inertia drop, second-order lag, "
                        "neutral stiffness",
    "flex-table-4-1": "Interface stiffness for neutral stability and for 1 arcsec "
                      "(Table 4-1, Fig 4-3)",
    "flex-codesign": "Least interface stiffness: bisection, CasADi co-design and LMI "
                     "certificates; bending filters; robust requirement",
    "iog-slewing": "IOG slewing, nonlinear three-body model (Section 5, Table 5-2)",
    "leveling-mechanism": "Leveling mechanism: balloon-shroud-gondola-capsule pendulum, two "
                          "actuator options",
    "spinup-errors": "Spin-up wobble, thrust-misalignment velocity dispersion and the error "
                     "plan (seed 002)",
    "payload-sensitivity": "Payload sensitivity of the IOG, SEPB and Floated Pallet over "
                           "sampled telescopes",
    "sensor-noise": "Sensor and actuator noise: RPE, APE and allowable levels for +-1 arcsec "
                    "(Section 7 e)",
    "sampling-quantisation": "Sampling and quantisation: sample rate, computation delay, gyro "
                             "and torque steps (Section 7 f)",
    "friction-wire": "Gimbal friction and wire-harness torques on IOG, SEPB and FP pointing "
                     "(Section 7)",
    "pointing-budget": "Combined pointing budget: crew motion, noise, sampling, quantisation, "
                       "friction",
    "calibration-validation": "Calibration validation: leave-one-out predictions, intervals "
                              "and sensitivities",
    "ocr-readings": "Alternative OCR readings: the affected results under each, and the one "
                    "the seed favours",
    "ips-trade": "Summary trade: IOG, SEPB and Floated Pallet (Tables 6-1 to 6-5)",
}


def unknown_study_message(name: str) -> str:
    """``unknown study; did you mean 'y'?`` for a name not in :data:`TITLES`."""
    from arcsec.hints import did_you_mean

    return f"unknown study{did_you_mean(name, TITLES)}"
