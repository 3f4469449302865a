"""arcsec: control-design workbench for precision pointing.

One import namespace over the project's top-level folders: ``arcsec.plants``
(``plants/``), ``arcsec.design`` (``design/``), ``arcsec.studies``
(``studies/``) and ``arcsec.reports`` (``reports/``). An installed wheel maps
them through setuptools' ``package-dir``; in a source checkout (editable
install, or ``python -m`` from the project root) the project root joins this
package's search path so the same names resolve to the same folders.
"""

from pathlib import Path as _Path

__version__ = "0.1.0"

_ROOT = _Path(__file__).resolve().parent.parent
if (_ROOT / "plants" / "__init__.py").is_file() and (_ROOT / "pyproject.toml").is_file():
    __path__.append(str(_ROOT))  # noqa: F821 - the package's own search path
