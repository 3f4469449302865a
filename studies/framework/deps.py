"""How a study reads the result of another study: through the runner, never by import.

A study module lists the studies it summarises in ``DEPENDS`` and reads each
with :func:`dependency`. The runner installs the resolver while it runs a
study, so a dependency is computed once per process (and taken from the
on-disk cache when the calling run uses it), and a study never imports the
runner or another study module.
"""

from __future__ import annotations

import contextvars
from collections.abc import Callable

from .base import StudyResult

#: ``(name, sets) -> StudyResult`` of the run in progress, installed by the runner.
RESOLVER: contextvars.ContextVar[Callable[[str, dict | None], StudyResult] | None] = \
    contextvars.ContextVar("arcsec_dependency_resolver", default=None)


class DependencyError(RuntimeError):
    """A study this study summarises failed, or was not declared in ``DEPENDS``."""


def dependency(name: str, sets: dict[str, str] | None = None) -> StudyResult:
    """The result of study ``name`` (declared in the calling study's ``DEPENDS``)."""
    resolver = RESOLVER.get()
    if resolver is None:
        raise DependencyError(f"study '{name}' can only be read while the runner runs a study "
                              "(arcsec run, or arcsec.studies.framework.runner.run_named)")
    return resolver(name, sets)
