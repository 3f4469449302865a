"""LAPACK routines that ``scipy.linalg.lapack`` does not wrap, from scipy's own LAPACK.

``scipy.linalg.cython_lapack`` exports every routine of the LAPACK that scipy
is linked with as a ``PyCapsule`` holding its function pointer (for Cython
modules). :func:`routine` reads that pointer with ``ctypes`` and declares the
Fortran calling convention (every argument by reference), so the routine runs
exactly as scipy's wrapped ones do, with no compiled code of our own and no
second LAPACK. Used for ``dhseqr`` without Schur vectors on a kept workspace
(:mod:`design.hessenberg`) and for ``dtrevc`` / ``ztrevc`` (:func:`trevc`): the
eigenvectors of a Schur factor by back substitution, which ``numpy.linalg.eig``
would recompute from a new Hessenberg and Schur reduction of a matrix that is
already (quasi-)triangular.
"""

from __future__ import annotations

import ctypes
import functools

import numpy as np
import scipy.linalg.cython_lapack

_CAPSULE_NAME = ctypes.pythonapi.PyCapsule_GetName
_CAPSULE_NAME.restype, _CAPSULE_NAME.argtypes = ctypes.c_char_p, [ctypes.py_object]
_CAPSULE_POINTER = ctypes.pythonapi.PyCapsule_GetPointer
_CAPSULE_POINTER.restype = ctypes.c_void_p
_CAPSULE_POINTER.argtypes = [ctypes.py_object, ctypes.c_char_p]
_ONE = ctypes.c_int(1)  # leading dimension of an output LAPACK does not reference
_POINTERS = (ctypes.c_void_p,)  # untyped argument pointers


@functools.cache
def routine(name: str, argtypes: tuple):
    """The LAPACK routine ``name`` of scipy's LAPACK as a ctypes function.

    Parameters
    ----------
    name : str
        LAPACK name, e.g. "dhseqr".
    argtypes : tuple
        The ctypes type of each argument (pointers: Fortran passes all by reference).

    Returns
    -------
    ctypes function
        Returns nothing; results come back through the arguments.
    """
    capsule = scipy.linalg.cython_lapack.__pyx_capi__[name]
    address = _CAPSULE_POINTER(capsule, _CAPSULE_NAME(capsule))
    return ctypes.CFUNCTYPE(None, *argtypes)(address)


def trevc(T: np.ndarray, side: str = "both"):
    """Eigenvectors of a real Schur factor or a complex triangular matrix (LAPACK ``?trevc``).

    Parameters
    ----------
    T : numpy.ndarray
        Square: real upper quasi-triangular with standardised 2x2 blocks (as
        ``scipy.linalg.schur`` returns it; ``dtrevc``), or complex upper triangular
        (``ztrevc``).
    side : {"both", "right"}, optional
        Left and right eigenvectors, or the right ones only.

    Returns
    -------
    VL : numpy.ndarray or None
        Shape (n, n), left vectors ``y^H T = λ y^H`` (None for ``side="right"``).
    VR : numpy.ndarray
        Shape (n, n), right vectors ``T x = λ x``. Column j belongs to the j-th
        diagonal eigenvalue; for a real ``T``, a 2x2 block at j, j+1 has the real and
        imaginary parts of the vector of its eigenvalue with positive imaginary part
        in columns j and j+1. Each vector has largest ``|Re| + |Im|`` equal to 1.

    Raises
    ------
    ValueError
        If ``T`` is not square or ``side`` is neither "both" nor "right".
    """
    if side not in ("both", "right"):
        raise ValueError(f"side must be 'both' or 'right', got {side!r}")
    real = not np.iscomplexobj(T)
    T = np.array(T, dtype=float if real else complex, order="F")  # a copy: ztrevc writes to T
    n = T.shape[0]
    if T.shape != (n, n):
        raise ValueError(f"trevc needs a square matrix, got shape {T.shape}")
    VR = np.empty((n, n), dtype=T.dtype, order="F")
    VL = np.empty((n, n), dtype=T.dtype, order="F") if side == "both" else None
    if n == 0:
        return VL, VR
    ld, found, info = ctypes.c_int(n), ctypes.c_int(0), ctypes.c_int(0)
    left = (VL.ctypes.data, ctypes.byref(ld)) if VL is not None else (None, ctypes.byref(_ONE))
    head = (b"B" if VL is not None else b"R", b"A", None, ctypes.byref(ld), T.ctypes.data,
            ctypes.byref(ld), *left, VR.ctypes.data, ctypes.byref(ld), ctypes.byref(ld),
            ctypes.byref(found))
    # Workspace held in names: a temporary's buffer could be freed before the call.
    if real:
        work = np.empty(3 * n)
        routine("dtrevc", _POINTERS * 14)(*head, work.ctypes.data, ctypes.byref(info))
    else:
        work, rwork = np.empty(2 * n, dtype=complex), np.empty(n)
        routine("ztrevc", _POINTERS * 15)(*head, work.ctypes.data, rwork.ctypes.data,
                                          ctypes.byref(info))
    if info.value:  # pragma: no cover - ?trevc only reports illegal arguments
        raise ValueError(f"LAPACK trevc rejected argument {-info.value}")
    return VL, VR
