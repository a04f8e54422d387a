"""The Python environment a Python FMU of this project runs in: recorded when the FMU is
built, put on ``sys.path`` when the FMU's slave module is imported.

This module uses the standard library only: :mod:`testbench.fmi.packaging` copies it into
every FMU it builds as the top-level module :data:`MODULE` (resources folder), so a slave
module can import it *before* anything of this project is importable::

    import testbench_fmu_environment
    testbench_fmu_environment.ensure(Path(__file__).parent)
    from testbench.scenario import load  # now importable

:func:`ensure` installs the recorded environment only when the project is missing:
pythonfmu 0.7.0 imports the slave module once per process (``sys.modules`` keeps it) and then
*executes the module's source again* for every new instance (to find the slave class), with
the first import's globals, so ``__file__`` may name the resources folder of an FMU instance
whose master has deleted it since (libcosim deletes its unpacked FMUs when an execution
ends).

What :func:`install` does and why (pythonfmu 0.7.0's exported library on Linux is not
linked against libpython: it uses the Python C API of the process that loads it):

* In a Python process (FMPy, libcosimpy, this project's own code) the interpreter is running
  already; the FMU's code runs in it, with its ``sys.path`` and ``sys.modules``. When that
  process is this project's environment, everything is importable and :func:`install` adds
  nothing.
* In another process whose ``libpython3.X.so`` was loaded with global symbols (a C or C++
  master started with ``LD_PRELOAD``), the library starts an interpreter of its own, whose
  ``sys.path`` holds that Python's standard library and site-packages only. :func:`install`
  then adds the recorded site-packages folders with :func:`site.addsitedir` (which runs their
  ``.pth`` files, so an editable install of this project is found) and the project's root.
"""

from __future__ import annotations

import json
import site
import sys
from pathlib import Path

MODULE = "testbench_fmu_environment"
"""The name this module has inside an FMU's resources folder."""

RECORD_FILE = "environment.json"
"""The record in an FMU's resources folder (:func:`record`)."""


def record(project_root: Path) -> dict[str, object]:
    """The running interpreter's environment: its version, ``sys.prefix``, its site-packages
    folders and ``project_root`` (the folder holding the project's packages)."""
    site_dirs = [*site.getsitepackages()]
    if site.ENABLE_USER_SITE:
        site_dirs.append(site.getusersitepackages())
    return {
        "python": f"{sys.version_info.major}.{sys.version_info.minor}",
        "prefix": sys.prefix,
        "site_dirs": [d for d in site_dirs if Path(d).is_dir()],
        "project_root": str(project_root),
    }


def install(resources: Path) -> list[str]:
    """Put the environment recorded in ``resources`` on ``sys.path`` (appended: the host's
    own entries keep their precedence); returns the entries added. A different Python
    version than the recorded one is refused (compiled extensions would not load)."""
    data = json.loads((resources / RECORD_FILE).read_text())
    running = f"{sys.version_info.major}.{sys.version_info.minor}"
    if data["python"] != running:
        raise RuntimeError(f"this FMU was built for Python {data['python']} (prefix "
                           f"{data['prefix']}); the process loading it runs Python {running}")
    before = list(sys.path)
    for folder in data["site_dirs"]:
        if folder not in sys.path:
            site.addsitedir(folder)
    if data["project_root"] not in sys.path:
        sys.path.append(data["project_root"])
    return [entry for entry in sys.path if entry not in before]


def ensure(resources: Path) -> None:
    """Make this project importable in a slave module: nothing when it is (a Python host of
    this environment, or a second instance, whose module pythonfmu runs again with a
    ``__file__`` whose folder may be gone), else :func:`install` from ``resources``."""
    try:
        import testbench  # noqa: F401
    except ModuleNotFoundError:  # a host without this project's environment
        install(resources)
