"""Build an FMI 2.0 co-simulation FMU from a pythonfmu slave module, cached by content.

:func:`build_python_fmu` is the one way this project packs Python code as an FMU (the
traffic FMU, :mod:`testbench.fmi.traffic`; the planner FMU). The FMU holds, in its
``resources/`` folder: the slave module, pythonfmu's own Python files, the bootstrap
:mod:`testbench.fmi.environment` (as ``testbench_fmu_environment.py``) with the building
interpreter's environment (``environment.json``), the build options (``options.json``, read by
the slave with :func:`read_options`) and any extra resource files; and pythonfmu's exported
library as ``binaries/<platform>/<modelIdentifier>.so`` (``.dll`` on Windows).

What the FMU needs on the host (pythonfmu 0.7.0, read from its exported library):

* **Python of the same minor version** as the building one (:func:`environment.record`
  stores it; :func:`environment.install` refuses another). The Linux library is *not* linked
  against ``libpython``: its Python C API symbols resolve in the loading process. A Python
  process (FMPy, libcosimpy) provides them, and the FMU's code then runs *inside that
  interpreter* (same ``sys.modules``, same GIL; the library inserts ``resources/`` at
  ``sys.path[0]`` and imports the slave module by its file name). A non-Python master must
  load ``libpython3.X.so`` with global symbols first (``LD_PRELOAD``); the library then calls
  ``Py_Initialize`` itself, and the recorded site-packages and project root give that
  interpreter this project's environment.
* **This project and its dependencies installed** where the FMU was built (the recorded
  ``sys.prefix`` / site-packages): the FMU carries the slave module, not the project.
* Nothing is downloaded at run time; no compiler is needed (the library is pythonfmu's
  prebuilt one).

Because the slave module is imported by its file name into the loading interpreter, two
FMUs loaded in one process need slave modules of different names, and a process that loaded
an FMU keeps that module's code even if the FMU is rebuilt.

The cache: the FMU is rebuilt only when its stamp changes (beside the FMU as
``NAME.fmu.sha256``): the slave source, the bootstrap's and this module's source, the
project's version,
pythonfmu's version, the build options, the extra resources and the recorded environment.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import os
import shutil
import sys
import tempfile
import zipfile
from collections.abc import Mapping
from pathlib import Path
from xml.etree import ElementTree

from testbench.fmi import environment

PROJECT = "frenet-mpc-testbench"
PROJECT_ROOT = Path(__file__).resolve().parents[2]
OPTIONS_FILE = "options.json"
"""The build options in an FMU's resources folder (:func:`read_options`)."""

OptionValue = str | int | float | bool


def read_options(resources: str | Path) -> dict[str, OptionValue]:
    """The build options of the FMU whose resources folder is ``resources`` (a slave calls
    this in ``__init__`` with its ``resources`` argument)."""
    return json.loads((Path(resources) / OPTIONS_FILE).read_text())


def _stamp(slave: bytes, options: Mapping[str, OptionValue],
           resources: Mapping[str, bytes], record: Mapping[str, object]) -> str:
    digest = hashlib.sha256()
    parts = (
        slave, Path(environment.__file__).read_bytes(), Path(__file__).read_bytes(),
        importlib.metadata.version(PROJECT).encode(),
        importlib.metadata.version("pythonfmu").encode(),
        json.dumps(dict(options), sort_keys=True).encode(),
        json.dumps(dict(record), sort_keys=True).encode(),
    )
    for part in parts:
        digest.update(hashlib.sha256(part).digest())
    for name in sorted(resources):
        digest.update(hashlib.sha256(name.encode() + b"\0" + resources[name]).digest())
    return digest.hexdigest()


def _complete_model_structure(packed: Path, out: Path) -> None:
    """Copy the FMU ``packed`` to ``out`` with ``ModelStructure/InitialUnknowns`` listing every
    output: FMI 2.0 requires it for outputs of ``initial = "calculated"`` (pythonfmu's
    default), which pythonfmu 0.7.0 leaves out (``fmpy.validation`` reports the gap)."""
    with zipfile.ZipFile(packed) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                root = ElementTree.fromstring(data)
                structure = root.find("ModelStructure")
                outputs = structure.find("Outputs") if structure is not None else None
                if outputs is not None and structure.find("InitialUnknowns") is None:
                    unknowns = ElementTree.SubElement(structure, "InitialUnknowns")
                    for unknown in outputs:
                        ElementTree.SubElement(unknowns, "Unknown", index=unknown.get("index"))
                ElementTree.indent(root)
                data = ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True)
            dst.writestr(item, data)


def build_python_fmu(slave_source: Path, out_path: Path, *,
                     options: Mapping[str, OptionValue] | None = None,
                     resources: Mapping[str, Path] | None = None,
                     force: bool = False) -> Path:
    """Build the FMU of the pythonfmu slave module ``slave_source`` at ``out_path``.

    ``slave_source`` must declare exactly one ``class Name(Fmi2Slave):`` (pythonfmu finds the
    class with that text) whose ``__init__`` registers the variables without side effects
    (pythonfmu instantiates it once while building). ``options`` (JSON values) are stored as
    ``options.json``; ``resources`` maps file names to files copied into ``resources/``.
    Returns ``out_path``; rebuilds only when the stamp (module docstring) changed, or
    ``force``.
    """
    from pythonfmu import FmuBuilder  # only when building

    options = dict(options or {})
    extra = {name: Path(path).read_bytes() for name, path in (resources or {}).items()}
    record = environment.record(PROJECT_ROOT)
    stamp = _stamp(slave_source.read_bytes(), options, extra, record)
    hash_file = out_path.with_suffix(out_path.suffix + ".sha256")
    if (not force and out_path.is_file() and hash_file.is_file()
            and hash_file.read_text().strip() == stamp):
        return out_path
    out_path.parent.mkdir(parents=True, exist_ok=True)
    module = slave_source.stem
    with tempfile.TemporaryDirectory(prefix="python-fmu-") as tmp_name:
        stage = Path(tmp_name) / "stage"
        stage.mkdir()
        script = stage / slave_source.name
        shutil.copyfile(slave_source, script)
        files = {
            f"{environment.MODULE}.py": Path(environment.__file__).read_bytes(),
            environment.RECORD_FILE: json.dumps(record, indent=1).encode(),
            OPTIONS_FILE: json.dumps(options, indent=1, sort_keys=True).encode(),
            **extra,
        }
        for name, content in files.items():
            (stage / name).write_bytes(content)
        packed = Path(tmp_name) / "packed.fmu"
        # pythonfmu imports the script by its name from its folder (and leaves that folder
        # on sys.path): neither may outlive the build in this process
        sys.modules.pop(module, None)
        try:
            FmuBuilder.build_FMU(script, dest=packed,
                                 project_files=[stage / name for name in files])
        finally:
            while str(stage) in sys.path:
                sys.path.remove(str(stage))
            sys.modules.pop(module, None)
        staged = out_path.with_name(f".{out_path.name}.{os.getpid()}.tmp")
        _complete_model_structure(packed, staged)
        os.replace(staged, out_path)  # atomic: parallel builders never see half a file
    hash_file.write_text(stamp + "\n")
    return out_path
