"""Build FMI 2.0 co-simulation FMUs from C sources with gcc.

:func:`build_fmu_from_sources` is the generic helper (a source folder with ``*.c`` files and
a ``modelDescription.xml``, plus optional generated headers): it compiles
``gcc -shared -fPIC -O2 -std=c99 ... -lm`` against the FMI 2.0 headers that FMPy ships,
zips ``modelDescription.xml``, ``binaries/linux64/<modelIdentifier>.so`` and ``sources/``,
and skips the work when a stored hash of every input matches. :func:`build_fmu` builds the
BMW-5-like two-track FMU of ``fmus/bmw5`` with its parameter header generated from
:mod:`vehicle.params`; :func:`default_fmu_path` builds it on first use.

Output folder: ``$TESTBENCH_FMU_DIR`` if set, else ``fmus/_build`` inside the package when it
is writable, else the user cache folder (``$XDG_CACHE_HOME`` or ``~/.cache``).
"""

from __future__ import annotations

import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import zipfile
from dataclasses import fields
from pathlib import Path

import fmpy

from vehicle.params import BMW5, GRAVITY, VehicleParams

BMW5_SOURCE_DIR = Path(__file__).parent / "bmw5"
BMW5_MODEL_IDENTIFIER = "bmw5_twotrack"
BMW5_FMU_NAME = f"{BMW5_MODEL_IDENTIFIER}.fmu"
CFLAGS = ("-shared", "-fPIC", "-O2", "-std=c99", "-Wall", "-Wextra")


class FmuBuildError(RuntimeError):
    """Compiling or packaging an FMU failed; the message holds the command and its stderr."""


def fmi2_header_dir() -> Path:
    """Folder of the FMI 2.0 C headers shipped with the installed FMPy."""
    path = Path(fmpy.__file__).parent / "c-code"
    if not (path / "fmi2Functions.h").is_file():
        raise FmuBuildError(f"FMI 2.0 headers not found in {path}; expected FMPy's c-code folder")
    return path


def default_fmu_dir() -> Path:
    """Where built FMUs go (see the module docstring)."""
    env = os.environ.get("TESTBENCH_FMU_DIR")
    if env:
        return Path(env)
    package_dir = Path(__file__).parent
    if os.access(package_dir, os.W_OK):
        return package_dir / "_build"
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(cache) / "frenet-mpc-testbench" / "fmus"


def _platform_folder() -> str:
    if sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64"):
        return "linux64"
    raise FmuBuildError(
        f"building FMUs is supported on linux x86_64 only; this is {sys.platform} "
        f"{platform.machine()}"
    )


def _inputs_hash(sources: dict[str, bytes], model_identifier: str) -> str:
    digest = hashlib.sha256()
    for part in (model_identifier, *CFLAGS, fmpy.__version__):
        digest.update(part.encode() + b"\0")
    for name in sorted(sources):
        digest.update(name.encode() + b"\0" + sources[name] + b"\0")
    return digest.hexdigest()


def build_fmu_from_sources(
    source_dir: Path,
    model_identifier: str,
    out_path: Path,
    generated: dict[str, str] | None = None,
    force: bool = False,
) -> Path:
    """Compile every ``*.c`` in ``source_dir`` into an FMU at ``out_path``.

    ``generated`` maps extra header file names to their text (written next to the sources
    for compilation and shipped under ``sources/``). Returns ``out_path``; rebuilds only when
    a source, a generated header, the flags or the FMPy version changed, or ``force``.
    """
    description = source_dir / "modelDescription.xml"
    c_files = sorted(source_dir.glob("*.c"))
    if not description.is_file() or not c_files:
        raise FmuBuildError(f"{source_dir} must hold modelDescription.xml and at least one .c file")
    sources = {p.name: p.read_bytes() for p in sorted(source_dir.iterdir()) if p.is_file()
               and p.suffix in (".c", ".h", ".xml")}  # fmt: skip
    for name, text in (generated or {}).items():
        sources[name] = text.encode()
    stamp = _inputs_hash(sources, model_identifier)
    hash_file = out_path.with_suffix(out_path.suffix + ".sha256")
    if (not force and out_path.is_file() and hash_file.is_file()
            and hash_file.read_text().strip() == stamp):  # fmt: skip
        return out_path

    folder = _platform_folder()
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="fmu-build-") as tmp_name:
        tmp = Path(tmp_name)
        src = tmp / "sources"
        src.mkdir()
        for name, content in sources.items():
            (src / name).write_bytes(content)
        library = tmp / f"{model_identifier}.so"
        command = [
            shutil.which("gcc") or "gcc", *CFLAGS, f"-I{src}", f"-I{fmi2_header_dir()}",
            *(str(src / p.name) for p in c_files), "-o", str(library), "-lm",
        ]  # fmt: skip
        try:
            result = subprocess.run(command, capture_output=True, text=True, check=False)
        except OSError as exc:
            raise FmuBuildError(f"cannot run {command[0]}: {exc}") from exc
        if result.returncode != 0:
            raise FmuBuildError(
                f"compiling {model_identifier} failed (exit {result.returncode}).\n"
                f"command: {' '.join(command)}\ncompiler stderr:\n{result.stderr}"
            )
        packed = tmp / "packed.fmu"
        with zipfile.ZipFile(packed, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.write(src / "modelDescription.xml", "modelDescription.xml")
            zf.write(library, f"binaries/{folder}/{model_identifier}.so")
            for name in sorted(sources):
                if name != "modelDescription.xml":
                    zf.write(src / name, f"sources/{name}")
        staged = out_path.with_name(f".{out_path.name}.{os.getpid()}.tmp")
        shutil.copyfile(packed, staged)
        os.replace(staged, out_path)  # atomic: parallel builders never see half a file
    hash_file.write_text(stamp + "\n")
    return out_path


def params_header(params: VehicleParams = BMW5) -> str:
    """C header text defining ``BMW5_GRAVITY`` and ``BMW5_DEFAULT_PARAMS`` (a designated
    initialiser of ``Bmw5Params``) from the Python parameter record, value for value."""
    groups = []
    for group in fields(params):
        record = getattr(params, group.name)
        members = ", ".join(f".{f.name} = {float(getattr(record, f.name))!r}"
                            for f in fields(record))  # fmt: skip
        groups.append(f"    .{group.name} = {{{members}}}")
    body = ", \\\n".join(groups)
    return (
        "/* Generated by fmus/build.py from vehicle/params.py: do not edit. */\n"
        "#ifndef BMW5_PARAMS_H\n#define BMW5_PARAMS_H\n"
        f"#define BMW5_GRAVITY {GRAVITY!r}\n"
        f"#define BMW5_DEFAULT_PARAMS {{ \\\n{body} \\\n}}\n#endif\n"
    )


def build_fmu(out_dir: Path | None = None, force: bool = False) -> Path:
    """Build (or reuse) ``bmw5_twotrack.fmu`` in ``out_dir`` (default :func:`default_fmu_dir`)."""
    target = (out_dir if out_dir is not None else default_fmu_dir()) / BMW5_FMU_NAME
    return build_fmu_from_sources(
        BMW5_SOURCE_DIR, BMW5_MODEL_IDENTIFIER, target,
        generated={"bmw5_params.h": params_header()}, force=force,
    )  # fmt: skip


def default_fmu_path() -> Path:
    """Path of the two-track FMU, built on first use (and after source changes)."""
    return build_fmu()
