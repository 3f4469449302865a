"""Sizing (design.sizing): least bandwidth and interface stiffness, checked independently.

Most cases use a small generic plant written here: a carrier on a soft
torsional suspension, a gimbal driven by a hinge torquer against the carrier
(with a weak harness spring), and a telescope on a compliant interface to the
gimbal; rate gyro on the telescope (the interface lies between sensor and
actuator, so it needs a least stiffness for stability), Table 2-4 gains on the
gimbal + telescope inertia, a crew-motion force profile as a torque on the
carrier. The independent check assembles the closed loop with python-control
(``feedback``), takes its eigenvalues with numpy and simulates it with
``scipy.signal.lsim`` on a fine grid, and bisects directly.
"""

from __future__ import annotations

import dataclasses
import json
import math

import control
import numpy as np
import pytest
import scipy.signal

from arcsec.design.constants import RAD_PER_ARCSEC
from arcsec.design.loops import Gyro, LoopChannel, PointingLoop, Torquer, loop_transfer
from arcsec.design.margins import loop_margins
from arcsec.design.sizing import (
    DISK,
    GAIN,
    PHASE,
    REQUIREMENT,
    STABILITY,
    Disturbance,
    MarginFloors,
    Requirement,
    SizingProblem,
    margins_of,
    size,
)
from arcsec.plants.ips.crew import CrewMotionProfile
from arcsec.plants.ips.gains import table_gains
from arcsec.plants.second_order import SecondOrderModel

TERM = "interface"


@dataclasses.dataclass(frozen=True)
class Plant:
    """The generic plant's constants (SI): inertias, suspension, interface at p = 1, lags."""

    J_carrier: float = 2000.0
    J_gimbal: float = 20.0
    J_telescope: float = 200.0
    suspension_hz: float = 0.5
    harness_nm_per_rad: float = 2000.0
    interface_hz: float = 10.0
    interface_damping: float = 0.01
    gyro_hz: float = 25.0
    torquer_hz: float = 50.0
    amplitude: float = 0.3  # N*m, peak of the crew-motion profile shape as a torque

    def model(self) -> SecondOrderModel:
        w_s, w_i = 2 * math.pi * self.suspension_hz, 2 * math.pi * self.interface_hz
        rel = np.array([[1.0, -1.0], [-1.0, 1.0]])

        def between(i, j, k):
            M = np.zeros((3, 3))
            M[np.ix_([i, j], [i, j])] = k * rel
            return M

        ground = np.zeros((3, 3))
        ground[0, 0] = self.J_carrier * w_s**2
        ground_d = np.zeros((3, 3))
        ground_d[0, 0] = 2 * 0.1 * self.J_carrier * w_s
        K = {"suspension": ground, "harness": between(0, 1, self.harness_nm_per_rad),
             TERM: between(1, 2, self.J_telescope * w_i**2)}
        D = {"suspension": ground_d,
             TERM: between(1, 2, 2 * self.interface_damping * self.J_telescope * w_i)}
        F = np.zeros((3, 4))
        F[:, 0] = [-1.0, 1.0, 0.0]  # hinge torque: + on the gimbal, - on the carrier
        F[0, 2] = 1.0               # the disturbance torque d_y on the carrier (d_x, d_z unused)
        M = np.diag([self.J_carrier, self.J_gimbal, self.J_telescope])
        eye = np.eye(3)
        return SecondOrderModel(
            name="generic", coords=("theta_c", "theta_g", "theta_t"), M=M, K_terms=K,
            D_terms=D, F=F, inputs=("torque_h", "d_x", "d_y", "d_z"), Cq=eye,
            q_outputs=("theta_c", "theta_g", "theta_t"), Cv=eye,
            v_outputs=("omega_c", "omega_g", "omega_t"), body_of_coord=("c", "g", "t"), N=eye,
            M_full=M, n_rigid=0)

    def loop(self, bandwidth_hz: float) -> PointingLoop:
        return PointingLoop((LoopChannel("omega_t", "torque_h", table_gains(
            self.J_gimbal + self.J_telescope, bandwidth_hz), Gyro(self.gyro_hz, 0.7),
            Torquer(self.torquer_hz)),))

    def problem(self, floors: MarginFloors | None = None, limit_arcsec: float = 1.0,
                metric: str = "peak") -> SizingProblem:
        model = self.model()

        def build(bandwidth_hz, p):
            return model.scaled(TERM, p).to_statespace(), self.loop(bandwidth_hz)

        dist = Disturbance(CrewMotionProfile("A", 0.8, self.amplitude, (0.0, 1.0, 0.0)),
                           ("d_x", "d_y", "d_z"), ("theta_t",), t_end_s=20.0, dt_s=0.005)
        return SizingProblem(build, dist, Requirement(limit_arcsec * RAD_PER_ARCSEC, metric),
                             (0.05, 10.0), (0.01, 25.0), floors)


# --- the independent check --------------------------------------------------------------


def _closed(plant: Plant, bandwidth_hz: float, p: float):
    """python-control closed loop (disturbance d_y -> theta_t) and its flexible eigenvalues."""
    P = plant.model().scaled(TERM, p).to_statespace()
    ch = plant.loop(bandwidth_hz).channels[0]
    K = control.ss(*ch.chain())
    P_loop = control.ss(P.A, P.B[:, [0]], P.C[[5]], np.zeros((1, 1)))   # torque_h -> omega_t
    cl = control.feedback(P_loop, K)                                        # states: plant, K
    # the disturbance enters the plant states; theta_t is plant output 2
    n = P.A.shape[0]
    B = np.vstack([P.B[:, [2]], np.zeros((cl.A.shape[0] - n, 1))])
    C = np.hstack([P.C[[2]], np.zeros((1, cl.A.shape[0] - n))])
    lam = np.linalg.eigvals(cl.A)
    flexible = lam[np.argsort(np.abs(lam))][1:]  # one free rate-integrator offset
    return (cl.A, B, C), flexible


def _peak_arcsec(plant: Plant, bandwidth_hz: float, p: float) -> float:
    """Peak |theta_t| (arcsec) by lsim on a 2 ms grid; inf when the closed loop is unstable."""
    (A, B, C), flexible = _closed(plant, bandwidth_hz, p)
    if np.max(flexible.real) >= 0:
        return math.inf
    prof = CrewMotionProfile("A", 0.8, plant.amplitude, (0.0, 1.0, 0.0))
    t = np.arange(0, 20.0 + 1e-9, 2e-3)
    _, y, _ = scipy.signal.lsim((A, B, C, np.zeros((1, 1))), prof.force(t), t)
    return float(np.max(np.abs(y))) / RAD_PER_ARCSEC


def _stable(plant: Plant, bandwidth_hz: float, p: float) -> bool:
    return bool(np.max(_closed(plant, bandwidth_hz, p)[1].real) < 0)


def _bisect(ok, lo: float, hi: float, rtol: float = 1e-4) -> float:
    """Least x in [lo, hi] with ok(x), assuming ok fails below and holds above it."""
    assert ok(hi) and not ok(lo)
    while hi / lo > 1 + rtol:
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


PERTURBED = {
    "nominal": Plant(),
    "heavier telescope": Plant(J_telescope=300.0),
    "lighter telescope": Plant(J_telescope=130.0),
    "softer suspension": Plant(suspension_hz=0.25),
    "stiffer suspension": Plant(suspension_hz=0.7),
    "slower gyro": Plant(gyro_hz=12.0),
}


@pytest.fixture(scope="module")
def sized():
    return {k: size(p.problem(), verify=False) for k, p in PERTURBED.items()}


def _ok(plant: Plant, f: float, p: float) -> bool:
    """Stable (numpy eigenvalues of the python-control loop) and lsim peak <= 1 arcsec."""
    return _stable(plant, f, p) and _peak_arcsec(plant, f, p) <= 1.0


@pytest.mark.parametrize("case", list(PERTURBED))
def test_sized_design_agrees_with_a_direct_bisection(sized, case):
    """Without margin floors: at the sized stiffness, the least bandwidth by direct bisection
    on the lsim peak error and the eigenvalues; at the sized bandwidth, the least stiffness
    by the same direct bisection; 2 % either side in bandwidth, the direct least stiffness
    is no smaller (the sized design is the least stiffness over bandwidth)."""
    plant, r = PERTURBED[case], sized[case]
    assert r.feasible and r.bandwidth_binding == REQUIREMENT
    f = _bisect(lambda x: _ok(plant, x, r.stiffness), r.bandwidth_hz / 1.5, r.bandwidth_hz,
                rtol=1e-3)
    p = _bisect(lambda x: _ok(plant, r.bandwidth_hz, x), r.stiffness / 3, r.stiffness * 1.01,
                rtol=1e-3)
    assert r.bandwidth_hz == pytest.approx(f, rel=0.01)
    assert r.stiffness == pytest.approx(p, rel=0.01)
    for k in (0.98, 1.02):
        assert not _ok(plant, r.bandwidth_hz * k, r.stiffness * 0.99), k


def test_the_perturbations_move_the_answer(sized):
    """The five perturbed systems are not the nominal one in disguise."""
    nominal = sized["nominal"]
    for case, r in sized.items():
        if case != "nominal":
            assert abs(math.log(r.bandwidth_hz / nominal.bandwidth_hz)) + abs(
                math.log(r.stiffness / nominal.stiffness)) > 0.02, case


def test_bandwidth_does_not_decrease_with_crew_amplitude():
    bandwidths = [size(dataclasses.replace(Plant(), amplitude=a).problem(), verify=False)
                  .bandwidth_hz for a in (0.15, 0.3, 0.6)]
    assert bandwidths == sorted(bandwidths) and bandwidths[-1] > bandwidths[0]


def test_bandwidth_against_telescope_inertia_follows_the_gain_scaling(sized):
    """With gains proportional to the inertia (Table 2-4) a heavier telescope needs *less*
    bandwidth: the disturbance torque reaching it is resisted by a loop as fast as before
    with a larger inertia (rigid telescope, ideal loop: error ~ 1/(J f^2), f ~ J^-1/2).
    This is the physics of these loops, not the reverse the issue text expected; the
    sized bandwidth is monotone in the inertia, and in that direction."""
    f = [sized[c].bandwidth_hz for c in ("lighter telescope", "nominal", "heavier telescope")]
    assert f[0] > f[1] > f[2]


def _margins_both_breaks(plant: Plant, f: float, p: float):
    P = plant.model().scaled(TERM, p).to_statespace()
    loop = plant.loop(f)
    return [loop_margins(loop_transfer(P, loop, at, 0), n_rigid=1, allow_unstable=True)
            for at in ("actuator", "sensor")]


@pytest.mark.parametrize("floors", [MarginFloors(), MarginFloors(10.0, 45.0, 0.6)])
def test_every_sized_design_meets_its_margin_floors_and_2_percent_below_fails(floors):
    plant = Plant()
    r = size(plant.problem(floors))
    assert r.feasible and r.verification.confirmed
    for m in _margins_both_breaks(plant, r.bandwidth_hz, r.stiffness):
        assert m.stable
        assert min(m.gain_margin_db, -m.lower_gain_margin_db) >= floors.gain_margin_db
        assert abs(m.phase_margin_deg) >= floors.phase_margin_deg
        assert m.disk.alpha >= floors.disk_margin
    # 2 % below each answer fails the requirement or a margin (independent route)
    for f, p, binding in ((0.98 * r.bandwidth_hz, r.stiffness, r.bandwidth_binding),
                          (r.bandwidth_hz, 0.98 * r.stiffness, r.stiffness_binding)):
        ms = _margins_both_breaks(plant, f, p)
        fails = (_peak_arcsec(plant, f, p) > 1.0 or not all(m.stable for m in ms)
                 or min(min(m.gain_margin_db, -m.lower_gain_margin_db) for m in ms)
                 < floors.gain_margin_db
                 or min(abs(m.phase_margin_deg) for m in ms) < floors.phase_margin_deg
                 or min(m.disk.alpha for m in ms) < floors.disk_margin)
        assert fails, (f, p, binding)
        assert binding in (REQUIREMENT, STABILITY, GAIN, PHASE, DISK)


def test_sensor_and_actuator_breaks_give_the_same_margins():
    """margins_of's fast path breaks at the actuator only, on this identity."""
    plant = Plant()
    m = margins_of(plant.model().to_statespace(), plant.loop(1.0))
    act, sen = [r for r in m.rows if r["break_point"] == "actuator"], \
        [r for r in m.rows if r["break_point"] == "sensor"]
    for a, s in zip(act, sen, strict=True):
        for key in ("gain_margin_db", "phase_margin_deg", "disk_margin"):
            assert a[key] == pytest.approx(s[key], rel=1e-6)
    fast = margins_of(plant.model().to_statespace(), plant.loop(1.0), full=False)
    assert fast.gain_margin_db == pytest.approx(m.gain_margin_db, rel=1e-3)
    assert fast.phase_margin_deg == pytest.approx(m.phase_margin_deg, rel=1e-3)
    assert fast.disk_margin == pytest.approx(m.disk_margin, rel=1e-6)


def test_infeasible_range_says_why():
    r = size(Plant().problem(limit_arcsec=1e-6), verify=False)
    assert not r.feasible and "no bandwidth" in r.infeasible_reason


def test_sensitivities_match_the_scaling_of_the_answer():
    """d log f / d log amplitude (implicit function theorem) against a central difference of
    explicit sizings at amplitudes x1.1 and /1.1."""
    def problem_of(k):
        return dataclasses.replace(dataclasses.replace(Plant(), amplitude=0.3 * k).problem(),
                                   rtol=5e-4)

    r = size(problem_of(1.0), {"crew-force amplitude": problem_of}, verify=False)
    up, down = (size(problem_of(k), verify=False) for k in (1.1, 1 / 1.1))
    for axis, value in (("bandwidth", lambda x: x.bandwidth_hz),
                        ("stiffness", lambda x: x.stiffness)):
        expected = math.log(value(up) / value(down)) / (2 * math.log(1.1))
        assert r.sensitivities["crew-force amplitude"][axis] == pytest.approx(expected,
                                                                               abs=0.05)


# --- IPS and the command line -----------------------------------------------------------


def test_wrong_kind_params_exit_2(capsys):
    from arcsec.cli import main
    from arcsec.plants.registry import PLANTS

    assert main(["size", "iog", "--params", str(PLANTS["sepb"].params_file)]) == 2
    err = capsys.readouterr().err
    assert "ips-sepb" in err and "ips-iog" in err and len(err.strip().splitlines()) == 1


def test_params_once_per_kind(capsys, tmp_path):
    from arcsec.cli import main
    from arcsec.plants.registry import PLANTS

    f = str(PLANTS["iog"].params_file)
    assert main(["size", "iog", "--params", f, "--params", f]) == 2
    assert "once per kind" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["iog", "sepb", "fp", "calibration"])
def test_params_template_loads_to_the_same_parameters(capsys, tmp_path, name):
    from arcsec.cli import main
    from arcsec.plants.params import load_params
    from arcsec.plants.registry import PLANTS, SCHEMAS, SHARED_PARAMS

    out = tmp_path / f"{name}.toml"
    assert main(["params", name, "--out", str(out)]) == 0
    text = out.read_text()
    assert text.count("# ") > 10 and "allowed" not in text.split("\n")[0]
    built_in = PLANTS[name].params_file if name in PLANTS else SHARED_PARAMS[name]
    a, b = load_params(out, SCHEMAS), load_params(built_in, SCHEMAS)
    assert a.kind == b.kind and set(a) == set(b)
    for key in a:
        assert np.array_equal(np.asarray(a[key]), np.asarray(b[key])), key


def test_size_iog_on_a_users_file(capsys, tmp_path):
    """A user's IOG file with a heavier telescope goes through --params (no sensitivities):
    the record names the file and its SHA-256, the answer is re-checked and meets every
    margin floor at every loop break."""
    from arcsec.cli import main

    assert main(["params", "iog", "--out", str(tmp_path / "my_iog.toml")]) == 0
    path = tmp_path / "my_iog.toml"
    path.write_text(path.read_text().replace("J6 = { value = [2260.0, 1980.0, 2530.0]",
                                             "J6 = { value = [2500.0, 2200.0, 2800.0]"))
    capsys.readouterr()
    assert main(["size", "iog", "--params", str(path), "--no-sensitivities", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    files = {f["kind"]: f for f in record["parameter_files"]}
    assert files["ips-iog"]["path"] == str(path) and not files["ips-iog"]["built_in"]
    assert len(files["ips-iog"]["sha256"]) == 64
    assert record["feasible"] and record["verification"]["confirmed"]
    m = record["margins"]
    assert m["gain_margin_db"] >= 6.0 and m["phase_margin_deg"] >= 30.0
    assert m["disk_margin"] >= 0.5
    assert {b["break_point"] for b in m["loop_breaks"]} == {"actuator", "sensor"}
    assert record["design_point"]["look_angle_deg"] == pytest.approx(65.0)
