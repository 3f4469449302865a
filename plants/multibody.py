"""A general linear multibody assembler for small motions about a reference pose.

Each rigid body has six full coordinates: the translation of its centre of
mass and a small rotation vector, both in the common reference frame (m, rad).
Connections add stiffness and damping (isolator sets, rotational springs) or
linear constraints (hinges, compliant interfaces, rigid joints, a fixed system
centre of mass). Constraints are eliminated by choosing, for every constraint,
the coordinates it names as dependent, so the remaining coordinates keep
physical names (``pedestal_x``, ``telescope_ry``).

The result is a :class:`~plants.second_order.SecondOrderModel` whose stiffness
and damping are sums of per-connection terms.

Sign conventions: a connection between ``a`` and ``b`` measures the motion of
``b`` relative to ``a``; an internal torque acts ``+T`` on ``b`` and ``-T`` on
``a``. ``"ground"`` is the inertial frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arcsec.plants.second_order import SecondOrderModel

GROUND = "ground"
_AXES = "xyz"


def skew(v) -> np.ndarray:
    """Cross-product matrix: ``skew(a) @ b == np.cross(a, b)``.

    Parameters
    ----------
    v : array_like
        3-vector ``a`` (any unit).

    Returns
    -------
    numpy.ndarray
        3 x 3 skew-symmetric matrix, same unit.
    """
    x, y, z = np.asarray(v, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rotation(axis: str, angle_rad: float) -> np.ndarray:
    """DCM of a rotation by ``angle_rad`` about reference axis ``'x'``, ``'y'`` or ``'z'``.

    The columns are the rotated body axes written in the reference frame, so the
    matrix maps body-frame components to reference-frame components.

    Parameters
    ----------
    axis : {"x", "y", "z"}
        Reference axis.
    angle_rad : float
        Rotation angle, rad.

    Returns
    -------
    numpy.ndarray
        3 x 3 body-to-reference DCM.
    """
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    i = _AXES.index(axis)
    R = np.eye(3)
    j, k = (i + 1) % 3, (i + 2) % 3
    R[j, j], R[j, k], R[k, j], R[k, k] = c, -s, s, c
    return R


@dataclass(frozen=True)
class Body:
    """A rigid body of the assembly.

    Attributes
    ----------
    name : str
        Body name.
    mass : float
        Mass, kg.
    inertia : numpy.ndarray
        3 x 3 inertia tensor about its CM in its own frame, kg*m^2.
    position : numpy.ndarray
        CM position in the reference frame, m.
    orientation : numpy.ndarray
        Body-to-reference DCM.
    """

    name: str
    mass: float
    inertia: np.ndarray
    position: np.ndarray
    orientation: np.ndarray

    @property
    def inertia_ref(self) -> np.ndarray:
        """Inertia about the CM in reference-frame components (kg*m^2)."""
        return self.orientation @ self.inertia @ self.orientation.T


@dataclass(frozen=True)
class _Constraint:
    name: str
    rows: np.ndarray          # (r, n_full)
    prefer: tuple[int, ...]   # full-coordinate indices preferred as dependent


class Assembly:
    """Builder for a linear multibody model; call :meth:`assemble` at the end.

    Parameters
    ----------
    name : str
        Model name.

    Attributes
    ----------
    bodies : list of Body
        The bodies added so far, in order (six full coordinates each: translation
        m, rotation rad, reference frame).
    """

    def __init__(self, name: str):
        self.name = name
        self.bodies: list[Body] = []
        self._K: dict[str, np.ndarray] = {}
        self._D: dict[str, np.ndarray] = {}
        self._constraints: list[_Constraint] = []
        self._inputs: list[tuple[str, np.ndarray]] = []
        self._q_outputs: list[tuple[str, np.ndarray]] = []
        self._v_outputs: list[tuple[str, np.ndarray]] = []

    # ----------------------------------------------------------------- bodies
    def add_body(self, name: str, mass: float, inertia, position=(0, 0, 0),
                 orientation=None) -> Body:
        """Add a rigid body.

        Parameters
        ----------
        name : str
            Body name (not ``"ground"``, not already used).
        mass : float
            Mass, kg.
        inertia : array_like
            3 principal moments or a 3x3 tensor about the CM, body frame, kg*m^2.
        position : array_like, optional
            CM position in the reference frame, m.
        orientation : array_like, optional
            Body-to-reference DCM (default identity).

        Returns
        -------
        Body
            The new body.

        Raises
        ------
        ValueError
            If the name is reserved or already used.
        """
        if name == GROUND or any(b.name == name for b in self.bodies):
            raise ValueError(f"body name '{name}' is reserved or already used")
        J = np.asarray(inertia, dtype=float)
        J = np.diag(J) if J.shape == (3,) else J
        C = np.eye(3) if orientation is None else np.asarray(orientation, dtype=float)
        body = Body(name, float(mass), J, np.asarray(position, dtype=float), C)
        self.bodies.append(body)
        return body

    def body(self, name: str) -> Body:
        """The body called ``name``.

        Parameters
        ----------
        name : str
            Body name.

        Returns
        -------
        Body
            The body.

        Raises
        ------
        KeyError
            If there is no such body.
        """
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(f"no body '{name}' in {self.name}; have {[b.name for b in self.bodies]}")

    @property
    def n_full(self) -> int:
        """Number of full coordinates, six per body."""
        return 6 * len(self.bodies)

    def _index(self, name: str) -> int:
        return [b.name for b in self.bodies].index(self.body(name).name)

    def point_map(self, name: str, point) -> np.ndarray:
        """Row block (3 x n_full) giving the displacement of ``point`` on a body.

        Parameters
        ----------
        name : str
            Body name (``"ground"`` gives zeros).
        point : array_like
            Point in the reference frame, m.

        Returns
        -------
        numpy.ndarray
            3 x n_full map from full coordinates to the point's displacement, m (ref frame).
        """
        G = np.zeros((3, self.n_full))
        if name == GROUND:
            return G
        b = self.body(name)
        i = 6 * self._index(name)
        G[:, i:i + 3] = np.eye(3)
        G[:, i + 3:i + 6] = -skew(np.asarray(point, dtype=float) - b.position)
        return G

    def rotation_map(self, name: str) -> np.ndarray:
        """Row block (3 x n_full) giving the rotation vector of a body.

        Parameters
        ----------
        name : str
            Body name (``"ground"`` gives zeros).

        Returns
        -------
        numpy.ndarray
            3 x n_full map from full coordinates to the rotation vector, rad (ref frame).
        """
        G = np.zeros((3, self.n_full))
        if name != GROUND:
            i = 6 * self._index(name)
            G[:, i + 3:i + 6] = np.eye(3)
        return G

    # ------------------------------------------------------------ connections
    def add_isolator_set(self, name: str, a: str, b: str, center, offsets, K, D,
                         frame=None) -> None:
        """Spring-dampers at ``center + offset`` for each offset.

        The rotational stiffness of the pattern follows from the offsets (seed eq 55).

        Parameters
        ----------
        name : str
            Connection name (a key of the model's ``K_terms``/``D_terms``).
        a, b : str
            The two bodies connected (either may be ``"ground"``).
        center : array_like
            Centre of the pattern, reference frame, m.
        offsets : array_like
            Offsets of the isolators from ``center`` (k x 3 or 3), reference frame, m.
        K : array_like
            Per-isolator stiffness along the three axes of ``frame``, N/m.
        D : array_like
            Per-isolator damping along the same axes, N*s/m.
        frame : array_like, optional
            DCM whose columns are the axes used, in the reference frame (default: the
            reference frame).
        """
        Cf = np.eye(3) if frame is None else np.asarray(frame, dtype=float)
        Kl, Dl = (Cf @ np.diag(np.asarray(v, dtype=float)) @ Cf.T for v in (K, D))
        Kt = np.zeros((self.n_full, self.n_full))
        Dt = np.zeros_like(Kt)
        for off in np.atleast_2d(np.asarray(offsets, dtype=float)):
            p = np.asarray(center, dtype=float) + off
            G = self.point_map(b, p) - self.point_map(a, p)
            Kt += G.T @ Kl @ G
            Dt += G.T @ Dl @ G
        self._add_terms(name, Kt, Dt)

    def add_rotational_spring(self, name: str, a: str, b: str, k, d, frame=None) -> None:
        """Rotational spring-damper on the rotation of ``b`` relative to ``a``.

        Parameters
        ----------
        name : str
            Connection name (a key of the model's ``K_terms``/``D_terms``).
        a, b : str
            The two bodies connected (either may be ``"ground"``).
        k : array_like
            Stiffness along the three axes of ``frame`` (diagonal), N*m/rad.
        d : array_like
            Damping along the same axes, N*m*s/rad.
        frame : array_like, optional
            DCM whose columns are the axes used, in the reference frame (default: the
            reference frame).
        """
        Cf = np.eye(3) if frame is None else np.asarray(frame, dtype=float)
        G = self.rotation_map(b) - self.rotation_map(a)
        kl = Cf @ np.diag(np.asarray(k, dtype=float)) @ Cf.T
        dl = Cf @ np.diag(np.asarray(d, dtype=float)) @ Cf.T
        self._add_terms(name, G.T @ kl @ G, G.T @ dl @ G)

    def add_hinge(self, name: str, a: str, b: str, point) -> None:
        """Frictionless gimbal at ``point``: translation rigid, rotation free.

        Parameters
        ----------
        name : str
            Connection name (a key of the model's ``K_terms``/``D_terms``).
        a, b : str
            The two bodies connected (either may be ``"ground"``).
        point : array_like
            Hinge point, reference frame, m.
        """
        self._point_constraint(name, a, b, point)

    def add_compliant_interface(self, name: str, a: str, b: str, point, k, d,
                                frame=None) -> None:
        """Translation rigid at ``point``, rotation through a spring-damper (``k``, ``d``).

        Parameters
        ----------
        name : str
            Connection name (a key of the model's ``K_terms``/``D_terms``).
        a, b : str
            The two bodies connected (either may be ``"ground"``).
        point : array_like
            Interface point, reference frame, m.
        k : array_like
            Rotational stiffness along the axes of ``frame``, N*m/rad.
        d : array_like
            Rotational damping along the same axes, N*m*s/rad.
        frame : array_like, optional
            DCM whose columns are the axes used, in the reference frame (default: the
            reference frame).
        """
        self._point_constraint(name, a, b, point)
        self.add_rotational_spring(name, a, b, k, d, frame)

    def add_rigid_joint(self, name: str, a: str, b: str, point) -> None:
        """Weld ``b`` to ``a`` at ``point`` (all six relative motions removed).

        Parameters
        ----------
        name : str
            Connection name (a key of the model's ``K_terms``/``D_terms``).
        a, b : str
            The two bodies connected (either may be ``"ground"``).
        point : array_like
            Joint point, reference frame, m.
        """
        self._point_constraint(name, a, b, point)
        rows = self.rotation_map(b) - self.rotation_map(a)
        self._constraints.append(_Constraint(name + "_rot", rows, self._prefer(b, a, 3)))

    def fix_center_of_mass(self, prefer: str | None = None) -> None:
        """Remove the system CM translation (seed eq 7): ``sum m_i x_i = 0``.

        External forces then act in the CM frame, which leaves every relative motion exact.

        Parameters
        ----------
        prefer : str, optional
            Body whose translation is eliminated (default: the heaviest).
        """
        rows = np.zeros((3, self.n_full))
        for i, b in enumerate(self.bodies):
            rows[:, 6 * i:6 * i + 3] = b.mass * np.eye(3)
        heavy = prefer or max(self.bodies, key=lambda b: b.mass).name
        i = 6 * self._index(heavy)
        self._constraints.append(_Constraint("center_of_mass", rows, tuple(range(i, i + 3))))

    def _prefer(self, b: str, a: str, offset: int) -> tuple[int, ...]:
        name = b if b != GROUND else a
        i = 6 * self._index(name) + offset
        return tuple(range(i, i + 3))

    def _point_constraint(self, name: str, a: str, b: str, point) -> None:
        rows = self.point_map(b, point) - self.point_map(a, point)
        self._constraints.append(_Constraint(name, rows, self._prefer(b, a, 0)))

    def _add_terms(self, name: str, Kt: np.ndarray, Dt: np.ndarray) -> None:
        if name in self._K:
            self._K[name] = self._K[name] + Kt
            self._D[name] = self._D[name] + Dt
        else:
            self._K[name], self._D[name] = Kt, Dt

    # ------------------------------------------------------- inputs, outputs
    def add_force_input(self, name: str, body: str, point, frame=None) -> None:
        """Three force inputs ``name_Fx/Fy/Fz`` at ``point`` on a body.

        Parameters
        ----------
        name : str
            Prefix of the input names.
        body : str
            Body the force acts on.
        point : array_like
            Point of application, reference frame, m.
        frame : array_like, optional
            DCM whose columns are the axes used, in the reference frame (default: the
            reference frame). Forces are in N along these axes.
        """
        Cf = np.eye(3) if frame is None else np.asarray(frame, dtype=float)
        G = self.point_map(body, point).T @ Cf
        for j, ax in enumerate(_AXES):
            self._inputs.append((f"{name}_F{ax}", G[:, j]))

    def add_torque_input(self, name: str, body: str, frame=None, reaction: str | None = None):
        """Three torque inputs ``name_Tx/Ty/Tz`` on ``body``.

        Parameters
        ----------
        name : str
            Prefix of the input names.
        body : str
            Body the torque acts on (``+T``).
        frame : array_like, optional
            DCM whose columns are the axes used, in the reference frame (default: the
            reference frame). Torques are in N*m along these axes.
        reaction : str, optional
            With a body here the torque is internal: ``-T`` acts on ``reaction``.
        """
        Cf = np.eye(3) if frame is None else np.asarray(frame, dtype=float)
        G = self.rotation_map(body)
        if reaction is not None:
            G = G - self.rotation_map(reaction)
        G = G.T @ Cf
        for j, ax in enumerate(_AXES):
            self._inputs.append((f"{name}_T{ax}", G[:, j]))

    def add_angle_outputs(self, name: str, body: str, frame=None, axes: str = _AXES,
                          relative_to: str | None = None, rates: bool = True) -> None:
        """Outputs ``name_theta_<ax>`` (rad) and ``name_omega_<ax>`` (rad/s) along ``frame`` axes.

        Parameters
        ----------
        name : str
            Prefix of the output names.
        body : str
            Body whose rotation is measured.
        frame : array_like, optional
            DCM whose columns are the axes used, in the reference frame (default: the
            reference frame).
        axes : str, optional
            Which axes to output, a subset of ``"xyz"``.
        relative_to : str, optional
            Body whose rotation is subtracted (default: none, inertial).
        rates : bool, optional
            Also output the rates ``name_omega_<ax>``.
        """
        Cf = np.eye(3) if frame is None else np.asarray(frame, dtype=float)
        G = self.rotation_map(body)
        if relative_to is not None:
            G = G - self.rotation_map(relative_to)
        G = Cf.T @ G
        for ax in axes:
            row = G[_AXES.index(ax)]
            self._q_outputs.append((f"{name}_theta_{ax}", row))
            if rates:
                self._v_outputs.append((f"{name}_omega_{ax}", row))

    def add_point_outputs(self, name: str, body: str, point, relative_to: str | None = None,
                          frame=None, rates: bool = False) -> None:
        """Outputs ``name_d<ax>`` (m): motion of ``point`` on ``body``, minus ``relative_to``.

        Parameters
        ----------
        name : str
            Prefix of the output names.
        body : str
            Body carrying the point.
        point : array_like
            The point, reference frame, m.
        relative_to : str, optional
            Body whose motion at the same point is subtracted.
        frame : array_like, optional
            DCM whose columns are the axes used, in the reference frame (default: the
            reference frame).
        rates : bool, optional
            Also output the velocities ``name_v<ax>`` (m/s).
        """
        Cf = np.eye(3) if frame is None else np.asarray(frame, dtype=float)
        G = self.point_map(body, point)
        if relative_to is not None:
            G = G - self.point_map(relative_to, point)
        G = Cf.T @ G
        for j, ax in enumerate(_AXES):
            self._q_outputs.append((f"{name}_d{ax}", G[j]))
            if rates:
                self._v_outputs.append((f"{name}_v{ax}", G[j]))

    # --------------------------------------------------------------- assemble
    def full_coordinate_names(self) -> list[str]:
        """Names of the full coordinates, six per body.

        Returns
        -------
        list of str
            ``<body>_x/y/z`` (translations, m) and ``<body>_rx/ry/rz`` (rotations, rad).
        """
        names = []
        for b in self.bodies:
            names += [f"{b.name}_{ax}" for ax in _AXES] + [f"{b.name}_r{ax}" for ax in _AXES]
        return names

    def mass_matrix_full(self) -> np.ndarray:
        """Block-diagonal mass matrix of the full coordinates.

        Returns
        -------
        numpy.ndarray
            n_full x n_full, kg (translations) and kg*m^2 (rotations, reference frame).
        """
        Mf = np.zeros((self.n_full, self.n_full))
        for i, b in enumerate(self.bodies):
            Mf[6 * i:6 * i + 3, 6 * i:6 * i + 3] = b.mass * np.eye(3)
            Mf[6 * i + 3:6 * i + 6, 6 * i + 3:6 * i + 6] = b.inertia_ref
        return Mf

    def independent_map(self) -> tuple[np.ndarray, list[int]]:
        """Map from the independent coordinates to the full ones.

        Returns
        -------
        N : numpy.ndarray
            ``q_full = N @ q`` (n_full x n_independent).
        independent : list of int
            Indices of the full coordinates kept as independent ones.

        Raises
        ------
        ValueError
            If the constraints are redundant or conflict.
        """
        n = self.n_full
        if not self._constraints:
            return np.eye(n), list(range(n))
        Ac = np.vstack([_pad_columns(list(c.rows), n) for c in self._constraints])
        dependent: list[int] = []
        for c in self._constraints:
            dependent += [i for i in c.prefer if i not in dependent]
        if len(dependent) != Ac.shape[0] or np.linalg.cond(Ac[:, dependent]) > 1e10:
            raise ValueError(f"{self.name}: constraints are redundant or conflict "
                             f"({Ac.shape[0]} rows, preferred coordinates not independent)")
        independent = [i for i in range(n) if i not in dependent]
        N = np.zeros((n, len(independent)))
        N[independent, range(len(independent))] = 1.0
        N[dependent] = -np.linalg.solve(Ac[:, dependent], Ac[:, independent])
        return N, independent

    def assemble(self, n_rigid: int | None = None) -> SecondOrderModel:
        """Eliminate constraints and return the reduced second-order model.

        Parameters
        ----------
        n_rigid : int, optional
            Number of free (zero-frequency) modes to record; by default counted from the
            stiffness null space (:func:`count_rigid_modes`).

        Returns
        -------
        SecondOrderModel
            The model in independent coordinates.
        """
        N, independent = self.independent_map()
        n = self.n_full
        Mf = self.mass_matrix_full()
        M = _sym(N.T @ Mf @ N)
        K_terms = {k: _sym(N.T @ _pad(v, n) @ N) for k, v in self._K.items()}
        D_terms = {k: _sym(N.T @ _pad(v, n) @ N) for k, v in self._D.items()}
        F = N.T @ _pad_columns([g for _, g in self._inputs], n).T
        Cq = _pad_columns([g for _, g in self._q_outputs], n) @ N
        Cv = _pad_columns([g for _, g in self._v_outputs], n) @ N
        names = self.full_coordinate_names()
        bodies = tuple(b.name for b in self.bodies for _ in range(6))
        if n_rigid is None:
            n_rigid = count_rigid_modes(M, sum(K_terms.values(), np.zeros_like(M)))
        return SecondOrderModel(
            name=self.name, coords=tuple(names[i] for i in independent), M=M,
            K_terms=K_terms, D_terms=D_terms, F=F, inputs=tuple(n for n, _ in self._inputs),
            Cq=Cq, q_outputs=tuple(n for n, _ in self._q_outputs),
            Cv=Cv, v_outputs=tuple(n for n, _ in self._v_outputs),
            body_of_coord=bodies, N=N, M_full=Mf, n_rigid=n_rigid)


def count_rigid_modes(M: np.ndarray, K: np.ndarray, rtol: float = 1e-9) -> int:
    """Number of zero-frequency modes of ``(M, K)``: eigenvalues of ``M^-1 K`` below ``rtol``.

    Parameters
    ----------
    M : numpy.ndarray
        Mass matrix (kg, kg*m^2).
    K : numpy.ndarray
        Stiffness matrix (N/m, N*m/rad).
    rtol : float, optional
        Threshold relative to the largest eigenvalue modulus.

    Returns
    -------
    int
        Number of free modes.
    """
    import scipy.linalg

    w = scipy.linalg.eigh(K, M, eigvals_only=True)
    scale = max(1.0, float(np.max(np.abs(w)))) if w.size else 1.0
    return int(np.sum(np.abs(w) <= rtol * scale))


def _pad(X: np.ndarray, n: int) -> np.ndarray:
    """Zero-pad a square matrix built before later bodies were added to ``n x n``."""
    out = np.zeros((n, n))
    out[:X.shape[0], :X.shape[1]] = X
    return out


def _pad_columns(rows: list[np.ndarray], n: int) -> np.ndarray:
    """Stack row vectors of possibly shorter length into a ``len(rows) x n`` matrix."""
    out = np.zeros((len(rows), n))
    for i, r in enumerate(rows):
        out[i, :r.size] = r
    return out


def _sym(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X + X.T)
