"""Extract an FMU into a folder whose resource URI pythonfmu 0.7.0 can read.

fmpy passes fmi2Instantiate the URI ``Path(unzip_dir, "resources").as_uri()``, which
percent-encodes every byte outside ``A-Z a-z 0-9 _ . - ~ /``. pythonfmu 0.7.0's binary
does not decode URIs: it replaces each ``%20`` by a space, deletes ``file://`` and takes
the rest as a folder. Any other encoded byte (a non-ASCII letter, ``%``, ``#``, ``?``,
``+``, ``@``, ...) or any other form of URI (``file:/x``, ``file://localhost/x``) gives a
folder without the FMU's ``slavemodule.txt`` and entry module; the binary then calls the
slave class it never found (a NULL pointer) and the process dies with SIGSEGV inside
fmi2Instantiate, before any Python code of the FMU runs (an entry module that is found
but fails is a clean failure: NULL, with a logged reason). So the host must get it
right: :func:`extract_fmu` picks a folder whose URI survives that treatment, and
:func:`unzip_dir_for` refuses, with a message, a folder that would not.

Host side only (imported by :mod:`lorentz_fmu.cosim.instance`, never by the FMUs).
"""

from __future__ import annotations

import os
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from urllib.parse import quote

from fmpy import extract

PREFIX = "lorentz_fmu_"  # mkdtemp adds [a-z0-9_] only: safe


class ExtractionPathError(ValueError):
    """An FMU cannot be extracted to, or run from, a folder (the message says why)."""


def pythonfmu_resource_folder(uri: str) -> str:
    """The folder pythonfmu 0.7.0's fmi2Instantiate reads for the resource location uri
    (found by probing its binary: only ``%20`` is decoded, ``file://`` is deleted)."""
    return uri.replace("%20", " ").replace("file://", "")


def resource_uri(unzip_dir: str | Path) -> str:
    """The fmuResourceLocation fmpy passes for an FMU extracted to unzip_dir."""
    return Path(os.path.abspath(unzip_dir), "resources").as_uri()


def unsafe_reason(unzip_dir: str | Path) -> str | None:
    """None if pythonfmu 0.7.0 finds unzip_dir's resources from fmpy's URI; else why not."""
    resources = os.path.join(os.path.abspath(unzip_dir), "resources")
    read = pythonfmu_resource_folder(resource_uri(unzip_dir))
    if read == resources:
        return None
    bad = sorted({c for c in resources if quote(c, safe="/ ") != c})
    which = " ".join(repr(c) for c in bad) if bad else "its form"
    return (
        f"the folder {str(unzip_dir)!r} cannot hold a pythonfmu FMU: its resource URI "
        f"{resource_uri(unzip_dir)!r} contains {which}, which pythonfmu 0.7.0 does not decode "
        f"(it would look in {read!r} and crash); use a folder whose path has only "
        "ASCII letters, digits, spaces and _ . - ~ /"
    )


def _candidate_roots() -> list[Path]:
    roots = [tempfile.gettempdir(), "/tmp", "/var/tmp"]
    try:
        roots.append(Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "lorentz-fmu")
    except RuntimeError:  # no home directory
        pass
    return list(dict.fromkeys(Path(os.path.abspath(r)) for r in roots))


def safe_folder() -> Path:
    """A new empty folder whose resource URI pythonfmu reads right: under the temp dir if
    its path allows, else under /tmp, /var/tmp or the user's cache dir (the caller removes it)."""
    tried = []
    for root in _candidate_roots():
        reason = unsafe_reason(root / (PREFIX + "x"))
        if reason:
            tried.append(f"{root} (unsafe path)")
            continue
        try:
            root.mkdir(parents=True, exist_ok=True)
            return Path(tempfile.mkdtemp(prefix=PREFIX, dir=root))
        except OSError as exc:
            tried.append(f"{root} ({exc.strerror or exc})")
    raise ExtractionPathError(
        "no folder to extract FMUs into: tried " + ", ".join(tried) + "; set TMPDIR to a writable "
        "folder whose path has only ASCII letters, digits, spaces and _ . - ~ /"
    )


def _description(fmu: Path) -> ET.Element | None:
    try:
        with zipfile.ZipFile(fmu) as z:
            return ET.fromstring(z.read("modelDescription.xml"))
    except (OSError, KeyError, zipfile.BadZipFile, ET.ParseError):
        return None  # fmpy reports an unreadable FMU itself


def _made_by_pythonfmu(fmu: Path) -> bool:
    root = _description(fmu)
    return root is not None and (root.get("generationTool") or "").startswith("PythonFMU")


def _check_same_fmu(fmu: Path, unzip_dir: Path) -> None:
    # pythonfmu checks no GUID: another FMU's folder would silently run that other unit.
    try:
        theirs = ET.parse(unzip_dir / "modelDescription.xml").getroot().get("guid")
    except (OSError, ET.ParseError):
        return  # fmpy reports a folder that is no FMU when it loads the binary
    root = _description(fmu)
    ours = root.get("guid") if root is not None else None
    if ours is not None and theirs != ours:
        raise ExtractionPathError(
            f"{fmu.name}: {unzip_dir} holds another FMU (guid {theirs}, not {ours}); "
            f"extract {fmu} there or leave unzip_dir unset"
        )


def _check_resources(fmu: Path, unzip_dir: Path) -> None:
    # pythonfmu crashes on a resources folder without its loader file or entry module too.
    loader = unzip_dir / "resources" / "slavemodule.txt"
    try:
        module = loader.read_text().strip()
    except (OSError, UnicodeDecodeError) as exc:
        why = getattr(exc, "strerror", None) or exc
        raise ExtractionPathError(
            f"{fmu.name}: {loader} cannot be read ({why}); pythonfmu needs it to load the unit"
        ) from None
    if not (unzip_dir / "resources" / f"{module}.py").is_file():
        raise ExtractionPathError(
            f"{fmu.name}: {loader} names the module {module!r}, which is not in {loader.parent}"
        )


def extract_fmu(fmu: str | Path, unzip_dir: str | Path | None = None) -> str:
    """The folder (absolute path) the FMU was extracted into: unzip_dir if given (its path
    must be safe, see :func:`unsafe_reason`), else a new folder from :func:`safe_folder`.

    Also what to pass ``fmpy.simulate_fmu`` (it accepts an extracted folder) when the temp
    dir's path is unsafe: ``simulate_fmu(extract_fmu("build/LorentzTorque.fmu"))``.
    """
    fmu = Path(fmu)
    if unzip_dir is not None:
        reason = unsafe_reason(unzip_dir)
        if reason and _made_by_pythonfmu(fmu):
            raise ExtractionPathError(f"{fmu.name}: {reason}")
        return os.fspath(extract(os.fspath(fmu), os.path.abspath(unzip_dir)))
    folder = safe_folder()
    try:
        return os.fspath(extract(os.fspath(fmu), os.fspath(folder)))
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise


def unzip_dir_for(fmu: str | Path, unzip_dir: str | Path | None = None) -> str:
    """The folder FmuInstance runs the FMU from: a new safe extraction if unzip_dir is None,
    else unzip_dir (already extracted by the caller), after checking that pythonfmu can
    load the unit from it. Raises ExtractionPathError instead of letting fmi2Instantiate crash."""
    fmu = Path(fmu)
    if unzip_dir is not None:
        folder = Path(os.path.abspath(unzip_dir))
        _check_same_fmu(fmu, folder)
        if _made_by_pythonfmu(fmu):
            reason = unsafe_reason(folder)
            if reason:
                raise ExtractionPathError(f"{fmu.name}: {reason}")
            _check_resources(fmu, folder)
        return os.fspath(folder)
    folder = Path(extract_fmu(fmu))
    try:
        if _made_by_pythonfmu(fmu):
            _check_resources(fmu, folder)
    except ExtractionPathError:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return os.fspath(folder)
