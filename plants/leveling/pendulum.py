"""The balloon-shroud-gondola-capsule pendulum of seed 001 (planar, linearised).

One tilt axis of the seed's 6-DOF pendulum (L1459-1531; reference
``seed001-leveling.md`` section 6.4). Coordinates (SI; angles from the
downward vertical, positive when the lower end of a link moves to +x)::

    balloon_x, balloon_y   balloon centre, horizontal and vertical (m)
    balloon_theta          balloon rotation; the shroud hangs from its bottom, R below (rad)
    shroud_theta, gondola_theta, capsule_theta                                   (rad)
    slider_u               capsule joint offset along the gondola's lateral axis (m)

Why a planar Lagrangian model and not :class:`plants.multibody.Assembly`: the
assembler has springs and constraints but no gravity (pre-load) stiffness of
hanging bodies, no buoyancy acting at the balloon centre, no virtual air mass on
one body's translation only, and no kinematically driven joint. Here every body
point's horizontal position is linear in the coordinates (small angles), the
kinetic energy is ``1/2 q'ᵀ Nᵀ M_full N q'`` (``M_full`` block-diagonal per
body), and the stiffness is the Hessian of the potential: each hanging point
drops ``Σ lever_j θ_j² / 2`` below its pose, and a body riding on the slider
rises by ``u θ_g``. The buoyancy (weight of everything, at the balloon centre)
cancels the linear terms and gives no rotational stiffness; a spring ``k_v`` on
``balloon_y`` sets the buoyancy-oscillation period. The result is a
:class:`~plants.second_order.SecondOrderModel` with named inputs and outputs.

Joint variants (``joint=``):

``"torque"``
    option 1: pin joint with a torque motor; no translator (the seed's chain).
``"pinned_slider"``
    option 2 as the reference writes it: the pin sits on a carriage that slides
    along the gondola's lateral axis, the capsule swings freely about it.
``"clamped_slider"``
    option 2 as the seed's hardware is drawn (L1597-1601: the release hub is
    bolted to the payload support that rides the translator): the capsule is
    clamped to the carriage, so ``capsule_theta = gondola_theta``.

Inputs: ``joint_torque`` (N*m, +on the capsule, -on the gondola; torque
variant), ``slider_force`` (N, along the slider; slider variants),
``wind_speed`` (m/s, acting through the linearised balloon drag ``c_w``).
Outputs: the angles and ``joint_x`` (m), ``balloon_x`` / ``balloon_y`` (m),
``slider_u`` or ``joint_angle``, and the rates ``capsule_omega``,
``gondola_omega``, ``balloon_vx``, ``slider_speed`` or ``joint_rate``.
Damping: the drag ``c_w`` on ``balloon_x`` and an assumed modal damping of the
passive pendulum (the seed gives none). The free (force-driven) slider is
unstable: the capsule slides down a tilted gondola, so it needs its servo.
:func:`prescribe` turns a slider variant into the kinematic form (slider
acceleration as input, actuator force as output).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import control
import numpy as np
import scipy.linalg

from arcsec.plants.multibody import count_rigid_modes
from arcsec.plants.params import ParamSet, Spec, load_params
from arcsec.plants.second_order import SecondOrderModel

G = 9.80665  # m/s^2
PARAMS_FILE = Path(__file__).parents[1] / "params" / "leveling.toml"
JOINTS = ("torque", "pinned_slider", "clamped_slider")

COORDS = ("balloon_x", "balloon_y", "balloon_theta", "shroud_theta", "gondola_theta",
          "capsule_theta", "slider_u")
_X, _Y, _TB, _TS, _TG, _TC, _U = range(7)
_ANGLES = [_TB, _TS, _TG, _TC]


def _length(text: str) -> Spec:
    return Spec("length", description=text)


LEVELING_SCHEMA: dict[str, dict[str, Spec]] = {"leveling": {
    "balloon.radius": _length("balloon radius R; the shroud hangs from the balloon bottom"),
    "balloon.mass": Spec("mass", description="balloon mass including He, m_b"),
    "balloon.added_mass": Spec("mass", description="virtual air mass on the balloon "
                               "translation, m_a"),
    "balloon.inertia": Spec("inertia", description="balloon inertia about its centre, I_b"),
    "shroud.length": _length("shroud (balloon train) length L"),
    "shroud.inertia": Spec("inertia", description="shroud inertia about its CM, I_s"),
    "shroud.mass": Spec("mass", rule="nonnegative", description="shroud mass m_s"),
    "gondola.mass": Spec("mass", description="gondola mass m_g"),
    "gondola.cm_to_shroud_joint": _length("gondola CM to the shroud-gondola joint, r"),
    "gondola.cm_to_capsule_joint": _length("gondola CM to the capsule-gondola joint, h"),
    "gondola.width": _length("gondola width R_gon (enters I_g)"),
    "capsule.mass": Spec("mass", description="capsule mass m_c"),
    "capsule.cm_to_joint": _length("capsule CM to the capsule-gondola joint, d"),
    "capsule.length": _length("capsule length h_cap (enters I_c)"),
    "capsule.radius": _length("capsule radius R_cap (enters I_c)"),
    "buoyancy.period": Spec("time", description="period of the vertical buoyancy oscillation"),
    "damping.modal_ratio": Spec("dimensionless", rule="damping_ratio", description="modal "
                                "damping ratio of the passive pendulum modes"),
    "translator.carriage_mass": Spec("mass", rule="nonnegative", description="moving mass of "
                                     "the option-2 slider carriage"),
}}


def load_leveling_params(path: str | Path | None = None,
                         overrides: dict[str, str] | None = None) -> ParamSet:
    """Validated ``leveling`` parameters.

    Parameters
    ----------
    path : str or Path, optional
        Parameter file (default: ``plants/params/leveling.toml``).
    overrides : dict of str to str, optional
        Overrides as value strings with units.

    Returns
    -------
    ParamSet
        The validated set (SI).
    """
    p = load_params(path or PARAMS_FILE, LEVELING_SCHEMA)
    return p.with_overrides(overrides) if overrides else p


def derived_inertias(p: ParamSet) -> dict[str, float]:
    """Gondola and capsule inertias about their CMs by the seed's formulas (L1521-1525).

    ``I_g = m_g (h + r)²/12 + m_g R_gon²/4`` and ``I_c = m_c h_cap²/12 + m_c R_cap²/4``
    (the OCR drops the square on ``R_cap``).

    Parameters
    ----------
    p : ParamSet
        A ``leveling`` parameter set.

    Returns
    -------
    dict of str to float
        ``gondola`` and ``capsule`` inertias, kg*m^2.
    """
    m_g, m_c = p["gondola.mass"], p["capsule.mass"]
    height = p["gondola.cm_to_shroud_joint"] + p["gondola.cm_to_capsule_joint"]
    return {"gondola": m_g * height**2 / 12 + m_g * p["gondola.width"] ** 2 / 4,
            "capsule": m_c * p["capsule.length"] ** 2 / 12 + m_c * p["capsule.radius"] ** 2 / 4}


@dataclass(frozen=True)
class Pendulum:
    """SI values of the chain; see the parameter file for sources.

    Attributes
    ----------
    balloon_radius : float
        Balloon radius R (the shroud hangs from its bottom), m.
    balloon_mass : float
        Balloon mass including He, kg.
    added_mass : float
        Virtual air mass on the balloon's horizontal translation, kg.
    balloon_inertia : float
        Balloon inertia about its centre, kg*m^2.
    shroud_length : float
        Shroud length, m.
    shroud_mass : float
        Shroud mass, kg.
    shroud_inertia : float
        Shroud inertia about its CM, kg*m^2.
    gondola_mass : float
        Gondola mass, kg.
    r : float
        Gondola CM to the shroud joint, m.
    h : float
        Gondola CM to the capsule joint, m.
    gondola_inertia : float
        Gondola inertia about its CM, kg*m^2.
    capsule_mass : float
        Capsule mass, kg.
    d : float
        Capsule CM to the joint, m.
    capsule_inertia : float
        Capsule inertia about its CM, kg*m^2.
    carriage_mass : float
        Moving mass of the translator carriage, kg.
    buoyancy_period : float
        Period of the vertical buoyancy oscillation, s.
    modal_damping : float
        Assumed modal damping ratio of the passive pendulum (dimensionless).
    """

    balloon_radius: float
    balloon_mass: float
    added_mass: float
    balloon_inertia: float
    shroud_length: float
    shroud_mass: float
    shroud_inertia: float
    gondola_mass: float
    r: float
    h: float
    gondola_inertia: float
    capsule_mass: float
    d: float
    capsule_inertia: float
    carriage_mass: float
    buoyancy_period: float
    modal_damping: float

    @classmethod
    def from_params(cls, p: ParamSet) -> Pendulum:
        """The chain of a ``leveling`` parameter set, inertias by :func:`derived_inertias`.

        Parameters
        ----------
        p : ParamSet
            A ``leveling`` parameter set.

        Returns
        -------
        Pendulum
            The SI values.
        """
        inertia = derived_inertias(p)
        return cls(
            balloon_radius=p["balloon.radius"], balloon_mass=p["balloon.mass"],
            added_mass=p["balloon.added_mass"], balloon_inertia=p["balloon.inertia"],
            shroud_length=p["shroud.length"], shroud_mass=p["shroud.mass"],
            shroud_inertia=p["shroud.inertia"], gondola_mass=p["gondola.mass"],
            r=p["gondola.cm_to_shroud_joint"], h=p["gondola.cm_to_capsule_joint"],
            gondola_inertia=inertia["gondola"], capsule_mass=p["capsule.mass"],
            d=p["capsule.cm_to_joint"], capsule_inertia=inertia["capsule"],
            carriage_mass=p["translator.carriage_mass"],
            buoyancy_period=p["buoyancy.period"], modal_damping=p["damping.modal_ratio"])

    def scaled(self, mass: float = 1.0, inertia: float = 1.0) -> Pendulum:
        """Gondola and capsule masses times ``mass`` and their inertias times ``inertia``.

        Parameters
        ----------
        mass : float, optional
            Mass factor (dimensionless).
        inertia : float, optional
            Inertia factor (dimensionless).

        Returns
        -------
        Pendulum
            The scaled copy.
        """
        return replace(self, gondola_mass=self.gondola_mass * mass,
                       capsule_mass=self.capsule_mass * mass,
                       gondola_inertia=self.gondola_inertia * inertia,
                       capsule_inertia=self.capsule_inertia * inertia)


@dataclass(frozen=True)
class _Body:
    name: str
    mass: float
    inertia: float
    lever: np.ndarray        # horizontal CM position per coordinate of COORDS (7,)
    rotation: int            # coordinate of the body's rotation
    hangs: bool = True       # weight hangs below the balloon centre
    on_slider: bool = False  # rides the slider (rises by u * gondola_theta)


def _bodies(pend: Pendulum, with_carriage: bool) -> list[_Body]:
    def lever(**terms) -> np.ndarray:
        v = np.zeros(7)
        for name, value in terms.items():
            v[{"x": _X, "tb": _TB, "ts": _TS, "tg": _TG}[name]] = value
        return v

    R, L = pend.balloon_radius, pend.shroud_length
    joint = joint_lever(pend)
    bodies = [
        _Body("balloon", pend.balloon_mass, pend.balloon_inertia, lever(x=1), _TB, hangs=False),
        _Body("shroud", pend.shroud_mass, pend.shroud_inertia, lever(x=1, tb=R, ts=L / 2), _TS),
        _Body("gondola", pend.gondola_mass, pend.gondola_inertia,
              lever(x=1, tb=R, ts=L, tg=pend.r), _TG),
        _Body("capsule", pend.capsule_mass, pend.capsule_inertia, joint + pend.d * np.eye(7)[_TC],
              _TC, on_slider=True),
    ]
    if with_carriage:
        bodies.insert(3, _Body("carriage", pend.carriage_mass, 0.0, joint, _TG, on_slider=True))
    return bodies


def _selection(joint: str, vertical: bool) -> np.ndarray:
    """Map ``T`` (7 x n) from the variant's independent coordinates to :data:`COORDS`."""
    if joint not in JOINTS:
        raise ValueError(f"unknown joint '{joint}' (have: {', '.join(JOINTS)})")
    keep = [_X, _Y, _TB, _TS, _TG, _TC, _U]
    if not vertical:
        keep.remove(_Y)
    if joint == "torque":
        keep.remove(_U)
    if joint == "clamped_slider":
        keep.remove(_TC)
    T = np.eye(7)[:, keep]
    if joint == "clamped_slider":
        T[_TC, keep.index(_TG)] = 1.0  # capsule_theta = gondola_theta
    return T


def _modal_damping(M: np.ndarray, K: np.ndarray, passive: list[int], ratio: float) -> np.ndarray:
    """``D`` giving every oscillating mode of ``(M, K)`` on ``passive`` the damping ``ratio``.

    ``D_pp = M_pp Φ diag(2 ζ ω) Φᵀ M_pp`` with mass-normalised modes Φ; modes
    at zero frequency (the balloon drift) stay undamped.
    """
    D = np.zeros_like(M)
    Mp, Kp = M[np.ix_(passive, passive)], K[np.ix_(passive, passive)]
    w2, phi = scipy.linalg.eigh(Kp, Mp)
    osc = w2 > 1e-9 * w2.max()
    shapes = Mp @ phi[:, osc]
    D[np.ix_(passive, passive)] = shapes @ np.diag(2 * ratio * np.sqrt(w2[osc])) @ shapes.T
    return D


def joint_lever(pend: Pendulum) -> np.ndarray:
    """Horizontal position of the capsule-gondola joint per coordinate of :data:`COORDS`.

    Parameters
    ----------
    pend : Pendulum
        The chain.

    Returns
    -------
    numpy.ndarray
        m per unit of each coordinate (m/rad for angles, m/m for translations).
    """
    v = np.zeros(7)
    v[[_X, _TB, _TS, _TG, _U]] = [1.0, pend.balloon_radius, pend.shroud_length,
                                  pend.r + pend.h, 1.0]
    return v


@dataclass(frozen=True)
class _Chain:
    """Kinematic map, body masses and gravity Hessian of a variant, in :data:`COORDS`."""

    bodies: list[_Body]
    N7: np.ndarray          # full body coordinates (x, y, rotation per body) <- COORDS
    M_full: np.ndarray      # block-diagonal body masses and inertias
    gravity: np.ndarray     # Hessian of the gravity potential (7 x 7)

    @property
    def vertical_mass(self) -> float:
        return float(sum(self.M_full[3 * i + 1, 3 * i + 1] for i in range(len(self.bodies))))


def _chain(pend: Pendulum, slider: bool) -> _Chain:
    bodies = _bodies(pend, with_carriage=slider)
    N7 = np.zeros((3 * len(bodies), 7))
    m_full = np.zeros(3 * len(bodies))
    gravity = np.zeros((7, 7))
    for i, b in enumerate(bodies):
        N7[3 * i] = b.lever
        N7[3 * i + 1, _Y] = 1.0
        N7[3 * i + 2, b.rotation] = 1.0
        translation = b.mass + (pend.added_mass if b.name == "balloon" else 0.0)
        m_full[3 * i:3 * i + 3] = translation, translation, b.inertia
        if b.hangs:
            gravity[_ANGLES, _ANGLES] += G * b.mass * b.lever[_ANGLES]
        if b.on_slider:
            gravity[_U, _TG] += G * b.mass
            gravity[_TG, _U] += G * b.mass
    return _Chain(bodies, N7, np.diag(m_full), gravity)


def build_leveling(pend: Pendulum, joint: str = "torque", drag_damping: float = 0.0,
                   vertical: bool = True) -> SecondOrderModel:
    """The linearised pendulum for one joint variant (see the module docstring).

    Stiffness terms ``gravity`` and ``buoyancy``; damping terms ``drag`` and
    ``structure`` (modal damping ``pend.modal_damping`` of the pendulum modes with
    the slider locked).

    Parameters
    ----------
    pend : Pendulum
        The chain.
    joint : {"torque", "pinned_slider", "clamped_slider"}, optional
        Joint variant.
    drag_damping : float, optional
        Linearised balloon drag ``c_w``, N*s/m: the force
        ``c_w (wind_speed - balloon_x')`` acts on the balloon centre.
    vertical : bool, optional
        False leaves out ``balloon_y``, which is decoupled from the rest at first order.

    Returns
    -------
    SecondOrderModel
        The model with the inputs and outputs of the module docstring.
    """
    T = _selection(joint, vertical)
    slider = joint != "torque"
    chain = _chain(pend, slider)
    e = np.eye(7)
    M = T.T @ chain.N7.T @ chain.M_full @ chain.N7 @ T
    M = 0.5 * (M + M.T)
    buoyancy = chain.vertical_mass * (2 * math.pi / pend.buoyancy_period) ** 2 * np.outer(
        e[_Y], e[_Y])
    K_terms = {"gravity": T.T @ chain.gravity @ T}
    if vertical:
        K_terms["buoyancy"] = T.T @ buoyancy @ T
    coords = tuple(COORDS[int(np.flatnonzero(T[:, j])[0])] for j in range(T.shape[1]))
    passive = [j for j, c in enumerate(coords) if c not in ("balloon_y", "slider_u")]
    D_terms = {"drag": drag_damping * T.T @ np.outer(e[_X], e[_X]) @ T,
               "structure": _modal_damping(M, K_terms["gravity"], passive, pend.modal_damping)}

    inputs = {"wind_speed": drag_damping * e[_X]}
    q_out = {"capsule_theta": e[_TC], "gondola_theta": e[_TG], "shroud_theta": e[_TS],
             "balloon_theta": e[_TB], "balloon_x": e[_X], "joint_x": joint_lever(pend)}
    v_out = {"capsule_omega": e[_TC], "gondola_omega": e[_TG], "balloon_vx": e[_X]}
    if vertical:
        q_out["balloon_y"] = e[_Y]
    if slider:
        inputs["slider_force"] = e[_U]
        q_out["slider_u"], v_out["slider_speed"] = e[_U], e[_U]
    else:
        inputs["joint_torque"] = e[_TC] - e[_TG]
        q_out["joint_angle"], v_out["joint_rate"] = e[_TC] - e[_TG], e[_TC] - e[_TG]
    return SecondOrderModel(
        name=f"leveling-{joint}", coords=coords, M=M, K_terms=K_terms, D_terms=D_terms,
        F=np.column_stack([T.T @ f for f in inputs.values()]), inputs=tuple(inputs),
        Cq=np.array([r @ T for r in q_out.values()]), q_outputs=tuple(q_out),
        Cv=np.array([r @ T for r in v_out.values()]), v_outputs=tuple(v_out),
        body_of_coord=tuple(b.name for b in chain.bodies for _ in range(3)), N=chain.N7 @ T,
        M_full=chain.M_full, n_rigid=count_rigid_modes(M, sum(K_terms.values())))


def equivalent_drag_damping(half_rho_cd_area: float, relative_speed_amplitude: float) -> float:
    """Describing-function damping of the drag ``k |v| v`` for ``v = V sin(ωt)``.

    The fundamental of ``k |v| v`` is ``(8 / 3π) k V · v``.

    Parameters
    ----------
    half_rho_cd_area : float
        ``k = ρ C_d A / 2``, kg/m.
    relative_speed_amplitude : float
        Relative speed amplitude ``V``, m/s.

    Returns
    -------
    float
        Equivalent viscous damping, N*s/m.
    """
    return 8.0 / (3.0 * math.pi) * half_rho_cd_area * relative_speed_amplitude


def static_response(model: SecondOrderModel, coord: str) -> dict[str, float]:
    """Equilibrium of the other coordinates per unit of ``coord`` held fixed.

    Solves ``K_rr q_r = -K_rc`` on the coordinates that carry stiffness; the
    balloon drift ``balloon_x`` has none and is left out.

    Parameters
    ----------
    model : SecondOrderModel
        A model from :func:`build_leveling`.
    coord : str
        The coordinate held fixed.

    Returns
    -------
    dict of str to float
        Each stiff coordinate's value per unit of ``coord`` (rad or m per unit).
    """
    c = model.coords.index(coord)
    K = model.K
    stiff = [i for i in range(len(model.coords)) if i != c and np.any(K[i])]
    q = np.linalg.solve(K[np.ix_(stiff, stiff)], -K[stiff, c])
    return {model.coords[i]: float(v) for i, v in zip(stiff, q, strict=True)}


def prescribe(model: SecondOrderModel, coord: str, force_input: str) -> control.StateSpace:
    """``model`` with ``coord`` moved kinematically: its acceleration is an input.

    Parameters
    ----------
    model : SecondOrderModel
        A model from :func:`build_leveling`.
    coord : str
        The coordinate to prescribe.
    force_input : str
        The actuator input that produces the motion; its column of ``F`` must act on
        ``coord`` alone.

    Returns
    -------
    control.StateSpace
        States ``[q_r, q_r', c, c']`` (``q_r`` the other coordinates, ``c`` = ``coord``).
        Inputs ``<coord>_accel`` (m/s^2 or rad/s^2) and every model input except
        ``force_input``; outputs the model's outputs plus ``force_input``, the actuator
        force (N or N*m) that produces the motion.

    Raises
    ------
    ValueError
        If ``force_input`` acts on other coordinates too.
    """
    n = len(model.coords)
    c = model.coords.index(coord)
    k_in = model.inputs.index(force_input)
    column = model.F[:, k_in]
    if np.any(np.delete(column, c)) or column[c] == 0:
        raise ValueError(f"input '{force_input}' must act on '{coord}' only")
    r = [i for i in range(n) if i != c]
    keep = [j for j in range(len(model.inputs)) if j != k_in]
    M, D, K, F = model.M, model.D, model.K, model.F[:, keep]
    Minv = np.linalg.inv(M[np.ix_(r, r)])
    nr = len(r)
    # q_r'' = Minv (F_r w - M_rc a - D_rr q_r' - D_rc c' - K_rr q_r - K_rc c)
    acc_x = -Minv @ np.hstack([K[np.ix_(r, r)], D[np.ix_(r, r)], K[r, c][:, None],
                               D[r, c][:, None]])
    acc_u = Minv @ np.hstack([-M[r, c][:, None], F[r]])
    A = np.zeros((2 * nr + 2, 2 * nr + 2))
    A[:nr, nr:2 * nr] = np.eye(nr)
    A[nr:2 * nr] = acc_x
    A[2 * nr, 2 * nr + 1] = 1.0
    B = np.zeros((2 * nr + 2, 1 + len(keep)))
    B[nr:2 * nr] = acc_u
    B[2 * nr + 1, 0] = 1.0
    # full coordinates and rates from the state; accelerations from state and input
    Pq = np.zeros((n, 2 * nr + 2))
    Pq[r, range(nr)] = 1.0
    Pq[c, 2 * nr] = 1.0
    Pv = np.zeros((n, 2 * nr + 2))
    Pv[r, range(nr, 2 * nr)] = 1.0
    Pv[c, 2 * nr + 1] = 1.0
    acc_state = np.zeros((n, 2 * nr + 2))
    acc_state[r] = A[nr:2 * nr]
    acc_input = np.zeros((n, B.shape[1]))
    acc_input[r] = B[nr:2 * nr]
    acc_input[c, 0] = 1.0
    force_x = (M[c] @ acc_state + D[c] @ Pv + K[c] @ Pq) / column[c]
    force_u = (M[c] @ acc_input - np.concatenate([[0.0], F[c]])) / column[c]
    C = np.vstack([model.Cq @ Pq, model.Cv @ Pv, force_x])
    Dm = np.vstack([np.zeros((len(model.outputs), B.shape[1])), force_u])
    states = ([model.coords[i] for i in r] + [f"{model.coords[i]}_dot" for i in r]
              + [coord, f"{coord}_dot"])
    return control.ss(A, B, C, Dm, name=f"{model.name}-kinematic", states=states,
                      inputs=[f"{coord}_accel"] + [model.inputs[j] for j in keep],
                      outputs=list(model.outputs) + [force_input])
