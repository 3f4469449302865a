"""Coupling structure of a state matrix: decoupled sets and triangular blocks.

The seed splits the two-body IOG model into decoupled sets (section 3.1.4) and
factors its characteristic equation into brackets (eq 44). Both follow from the
sparsity pattern of the closed-loop state matrix:

* :func:`coupled_sets` - connected components of the undirected coupling graph
  (states that influence each other in either direction);
* :func:`triangular_blocks` - strongly connected components of the directed
  graph, in an order that makes ``A`` block lower-triangular; the
  characteristic polynomial is the product of the blocks' polynomials.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph


@dataclass(frozen=True)
class StateBlock:
    """A set of states, its sub-matrix eigenvalues and monic characteristic polynomial.

    Attributes
    ----------
    states : tuple of str
        Names of the states in the block.
    indices : tuple of int
        Their indices in the state vector.
    eigenvalues : numpy.ndarray
        Eigenvalues of the block's sub-matrix, 1/s.
    monic_poly : numpy.ndarray
        Coefficients of its monic characteristic polynomial, highest power first
        (coefficient of ``s^k`` in 1/s^(n-k)).
    """

    states: tuple[str, ...]
    indices: tuple[int, ...]
    eigenvalues: np.ndarray
    monic_poly: np.ndarray


def _pattern(A: np.ndarray, rtol: float) -> scipy.sparse.csr_matrix:
    tol = rtol * max(1.0, float(np.max(np.abs(A))))
    return scipy.sparse.csr_matrix((np.abs(A) > tol).astype(int))


def _blocks(A: np.ndarray, names, connection: str, rtol: float) -> list[StateBlock]:
    n, labels = scipy.sparse.csgraph.connected_components(_pattern(A, rtol), directed=True,
                                                          connection=connection)
    out = []
    for k in range(n):
        idx = tuple(int(i) for i in np.flatnonzero(labels == k))
        sub = A[np.ix_(idx, idx)]
        lam = np.linalg.eigvals(sub)
        out.append(StateBlock(tuple(names[i] for i in idx), idx, lam, np.real(np.poly(lam))))
    return sorted(out, key=lambda b: b.indices[0])


def coupled_sets(A: np.ndarray, names, rtol: float = 1e-12) -> list[StateBlock]:
    """Connected components of the undirected coupling graph of ``A``.

    Parameters
    ----------
    A : array_like
        State matrix, 1/s (square).
    names : sequence of str
        State names, one per row of ``A``.
    rtol : float, optional
        Entries below ``rtol * max(1, max|A|)`` count as zero.

    Returns
    -------
    list of StateBlock
        The sets, ordered by their first state index.
    """
    return _blocks(np.asarray(A, float), list(names), "weak", rtol)


def triangular_blocks(A: np.ndarray, names, rtol: float = 1e-12) -> list[StateBlock]:
    """Strongly connected components of the directed coupling graph of ``A``.

    Parameters
    ----------
    A : array_like
        State matrix, 1/s (square).
    names : sequence of str
        State names, one per row of ``A``.
    rtol : float, optional
        Entries below ``rtol * max(1, max|A|)`` count as zero.

    Returns
    -------
    list of StateBlock
        The blocks, ordered by their first state index; the characteristic polynomial
        of ``A`` is the product of their ``monic_poly``.
    """
    return _blocks(np.asarray(A, float), list(names), "strong", rtol)


def block_containing(blocks: list[StateBlock], state: str) -> StateBlock:
    """The block that holds ``state``.

    Parameters
    ----------
    blocks : list of StateBlock
        Blocks from :func:`coupled_sets` or :func:`triangular_blocks`.
    state : str
        State name.

    Returns
    -------
    StateBlock
        The first block whose ``states`` include ``state``.

    Raises
    ------
    KeyError
        If no block holds the state.
    """
    for b in blocks:
        if state in b.states:
            return b
    raise KeyError(f"no block holds state '{state}'")
