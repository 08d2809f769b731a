"""Set up everything tsrrlca needs, idempotently, then run a command in that set-up.

Usage (from the checkout, with any Python >= 3.11; only the standard library is used here)::

    python3 -m tsrrlca.bootstrap reproduce -o results     # the main job: `tsrrlca reproduce ...`
    python3 -m tsrrlca.bootstrap test                     # the test suite (pytest)
    python3 -m tsrrlca.bootstrap tsrrlca ARGS...          # any tsrrlca command
    python3 -m tsrrlca.bootstrap setup                    # only install

What it ensures, in this order:

1. An SWI-Prolog >= 9.1.12 (janus needs it). Taken from ``$TSRRLCA_SWIPL`` (a ``swipl``
   binary) if set, else the one recorded by an earlier run, else a suitable ``swipl`` on PATH,
   else the distribution's package when its version is new enough (Debian 13), else built from
   Debian 13's source package into a cache outside the checkout
   (``$XDG_CACHE_HOME/tsrrlca/swipl-9.2.9``, about a minute on 2 cores, done once per machine).
2. A virtual environment ``.venv`` in the checkout, with the project installed in it (editable,
   with the test extras) and janus-swi compiled against that SWI-Prolog.
3. The path of that ``swipl`` recorded in the venv (``.venv/tsrrlca-swipl``), where
   :mod:`tsrrlca.relational.prolog` finds it.

A second run checks the stamps and costs a few seconds.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / ".venv"
SWIPL_RECORD = VENV / "tsrrlca-swipl"
STAMP = VENV / "tsrrlca-install.json"

MIN_SWIPL = (9, 1, 12)
SOURCE_VERSION = "9.2.9"
SOURCE_TARBALL = "swi-prolog_9.2.9+dfsg.orig.tar.gz"
SOURCE_SHA256 = "6d6f2dd6e4558bccb7c87cc7a5cbcf582503384a5fa890efba0ae91a0aaf2258"
SOURCE_SUITE = "trixie"
SWIPL_PACKAGES = "clib;plunit;swipy;readline;chr;sgml;http;nlp;zlib;utf8proc"
BUILD_DEBS = [
    "cmake", "ninja-build", "gcc", "g++", "make", "libgmp-dev", "zlib1g-dev",
    "libreadline-dev", "libncurses-dev", "libssl-dev", "pkg-config",
]


class SetupError(RuntimeError):
    """Set-up cannot go on; the message says what to do."""


def say(message: str) -> None:
    print(f"[setup] {message}", file=sys.stderr, flush=True)


def run(cmd: list[str], **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, check=True, **kwargs)


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "tsrrlca"


# --------------------------------------------------------------------------- SWI-Prolog


def swipl_version(swipl: str | Path) -> tuple[int, int, int] | None:
    """The version of a ``swipl`` binary, or None if it does not run."""
    try:
        # A stale SWI_HOME_DIR (another installation's) makes even the right swipl fail here.
        env = {k: v for k, v in os.environ.items() if k != "SWI_HOME_DIR"}
        out = subprocess.run(
            [str(swipl), "--dump-runtime-variables"],
            capture_output=True, text=True, timeout=30, env=env,
        ).stdout
    except (OSError, subprocess.TimeoutExpired):
        return None
    match = re.search(r'PLVERSION="(\d+)"', out)
    if not match:
        return None
    v = int(match.group(1))
    return (v // 10000, v // 100 % 100, v % 100)


def usable(swipl: str | Path | None) -> bool:
    version = swipl_version(swipl) if swipl else None
    return version is not None and version >= MIN_SWIPL


def distribution_swipl() -> Path | None:
    """Install the distribution's SWI-Prolog when it is new enough (Debian 13 and later)."""
    if shutil.which("apt-cache") is None or os.geteuid() != 0:
        return None
    out = subprocess.run(
        ["apt-cache", "policy", "swi-prolog-nox"], capture_output=True, text=True
    ).stdout
    if "Candidate:" not in out:
        subprocess.run(["apt-get", "update", "-qq"], check=False)
        out = subprocess.run(
            ["apt-cache", "policy", "swi-prolog-nox"], capture_output=True, text=True
        ).stdout
    match = re.search(r"Candidate:\s*(\d+)\.(\d+)\.(\d+)", out)
    if not match or tuple(int(g) for g in match.groups()) < MIN_SWIPL:
        return None
    say(f"installing the distribution's swi-prolog-nox {'.'.join(match.groups())}")
    run(["apt-get", "install", "-y", "-qq", "swi-prolog-nox"], env=_apt_env())
    return Path("/usr/bin/swipl")


def _apt_env() -> dict[str, str]:
    return {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}


def _missing_debs(names: list[str]) -> list[str]:
    missing = []
    for name in names:
        res = subprocess.run(
            ["dpkg-query", "-W", "-f=${Status}", name], capture_output=True, text=True
        )
        if "install ok installed" not in res.stdout:
            missing.append(name)
    return missing


def _debian_mirror() -> str:
    """The Debian mirror this machine's own apt sources use (never a host written here)."""
    texts = []
    for path in [Path("/etc/apt/sources.list"), *sorted(Path("/etc/apt/sources.list.d").glob("*"))]:
        if path.suffix in (".list", ".sources") or path.name == "sources.list":
            try:
                texts.append(path.read_text())
            except OSError:
                continue
    for text in texts:
        for uri in re.findall(r"(?m)^\s*URIs:\s*(\S+)", text) + re.findall(
            r"(?m)^\s*deb(?:-src)?\s+(?:\[[^\]]*\]\s+)?(\S+)", text
        ):
            if "security" not in uri and "debian" in uri and uri.startswith("http"):
                return uri.rstrip("/")
    raise SetupError(
        "no Debian mirror found in /etc/apt/sources.list*; install SWI-Prolog >= 9.1.12 yourself "
        "and set TSRRLCA_SWIPL=/path/to/swipl"
    )


def _fetch_source_tarball(dest: Path) -> Path:
    tarball = dest / SOURCE_TARBALL
    if tarball.exists() and _sha256(tarball) == SOURCE_SHA256:
        return tarball
    mirror = _debian_mirror()
    with tempfile.TemporaryDirectory(prefix="tsrrlca-apt-") as tmp:
        os.chmod(tmp, 0o755)  # apt's unprivileged download user must reach the lists
        lists = Path(tmp, "lists")
        (lists / "partial").mkdir(parents=True)
        source_list = Path(tmp, "sources.list")
        source_list.write_text(
            f"deb-src [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] "
            f"{mirror} {SOURCE_SUITE} main\n"
        )
        apt_opts = [
            "-o", f"Dir::Etc::SourceList={source_list}",
            "-o", "Dir::Etc::SourceParts=/dev/null",
            "-o", f"Dir::State::Lists={lists}",
        ]
        say(f"looking up swi-prolog {SOURCE_VERSION} in the {SOURCE_SUITE} sources")
        run(["apt-get", *apt_opts, "update", "-qq"], env=_apt_env())
        uris = subprocess.run(
            ["apt-get", *apt_opts, "source", "--print-uris", "swi-prolog"],
            capture_output=True, text=True, check=True,
        ).stdout
    match = re.search(r"'(\S+/" + re.escape(SOURCE_TARBALL.replace("+", "%2b")) + r")'", uris)
    if not match:
        raise SetupError(f"the {SOURCE_SUITE} sources do not list {SOURCE_TARBALL}")
    say(f"downloading {SOURCE_TARBALL} (12 MB)")
    partial = tarball.with_suffix(".part")
    with urllib.request.urlopen(match.group(1), timeout=120) as response, open(partial, "wb") as f:
        shutil.copyfileobj(response, f)
    if _sha256(partial) != SOURCE_SHA256:
        partial.unlink()
        raise SetupError(f"{SOURCE_TARBALL}: checksum mismatch (expected {SOURCE_SHA256})")
    partial.replace(tarball)
    return tarball


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def build_swipl() -> Path:
    """Build SWI-Prolog from Debian 13's source package into the cache (once per machine)."""
    prefix = cache_dir() / f"swipl-{SOURCE_VERSION}"
    swipl = prefix / "bin" / "swipl"
    if usable(swipl):
        return swipl
    if shutil.which("apt-get") is None:
        raise SetupError(
            f"no SWI-Prolog >= {'.'.join(map(str, MIN_SWIPL))} found and this is not a Debian-like "
            "system: install SWI-Prolog 9.2 (https://www.swi-prolog.org/download) and set "
            "TSRRLCA_SWIPL=/path/to/swipl"
        )
    missing = _missing_debs(BUILD_DEBS)
    if missing:
        if os.geteuid() != 0:
            raise SetupError(
                "building SWI-Prolog needs these packages: sudo apt-get install "
                + " ".join(missing)
            )
        say("installing build tools: " + " ".join(missing))
        subprocess.run(["apt-get", "update", "-qq"], check=False)
        run(["apt-get", "install", "-y", "-qq", *missing], env=_apt_env())
    downloads = cache_dir() / "downloads"
    downloads.mkdir(parents=True, exist_ok=True)
    tarball = _fetch_source_tarball(downloads)
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="tsrrlca-swipl-", dir=cache_dir()) as tmp:
        say(f"building SWI-Prolog {SOURCE_VERSION} into {prefix} (about a minute)")
        with tarfile.open(tarball) as tar:
            tar.extractall(tmp, filter="tar")
        (source,) = [p for p in Path(tmp).iterdir() if p.is_dir()]
        build = source / "build"
        build.mkdir()
        staging = Path(tmp, "prefix")
        log = cache_dir() / "swipl-build.log"
        with open(log, "w") as out:
            try:
                run(
                    [
                        "cmake", "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
                        f"-DCMAKE_INSTALL_PREFIX={prefix}", "-DINSTALL_DOCUMENTATION=OFF",
                        "-DBUILD_TESTING=OFF", f"-DSWIPL_PACKAGE_LIST={SWIPL_PACKAGES}", "..",
                    ],
                    cwd=build, stdout=out, stderr=subprocess.STDOUT,
                )
                run(["ninja"], cwd=build, stdout=out, stderr=subprocess.STDOUT)
                run(
                    ["ninja", "install"], cwd=build, stdout=out, stderr=subprocess.STDOUT,
                    env={**os.environ, "DESTDIR": str(staging)},
                )
            except subprocess.CalledProcessError as exc:
                raise SetupError(f"building SWI-Prolog failed; see {log}") from exc
        # Install atomically: the staged tree replaces any half-built prefix in one rename.
        built = staging / prefix.relative_to(prefix.anchor)
        if prefix.exists():
            shutil.rmtree(prefix)
        prefix.parent.mkdir(parents=True, exist_ok=True)
        built.rename(prefix)
    say(f"built SWI-Prolog in {time.monotonic() - started:.0f} s")
    if not usable(swipl):
        raise SetupError(f"the SWI-Prolog built in {prefix} does not run")
    return swipl


def find_swipl() -> Path:
    """The ``swipl`` to use, installing or building one when none is suitable."""
    env = os.environ.get("TSRRLCA_SWIPL")
    if env:
        if not usable(env):
            raise SetupError(
                f"TSRRLCA_SWIPL={env}: not an SWI-Prolog >= {'.'.join(map(str, MIN_SWIPL))}"
            )
        return Path(env)
    if SWIPL_RECORD.exists():
        recorded = SWIPL_RECORD.read_text().strip()
        if usable(recorded):
            return Path(recorded)
    on_path = shutil.which("swipl")
    if on_path and usable(on_path):
        return Path(on_path)
    return distribution_swipl() or build_swipl()


# --------------------------------------------------------------------------- the venv


def venv_python() -> Path:
    return VENV / "bin" / "python"


def _install_fingerprint(swipl: Path) -> dict[str, str]:
    return {
        "pyproject": _sha256(ROOT / "pyproject.toml"),
        "swipl": str(swipl),
        "python": sys.version.split()[0],
    }


def ensure_venv(swipl: Path) -> None:
    fingerprint = _install_fingerprint(swipl)
    if venv_python().exists() and STAMP.exists():
        try:
            if json.loads(STAMP.read_text()) == fingerprint:
                return
        except json.JSONDecodeError:
            pass
    if not venv_python().exists():
        say(f"creating the virtual environment {VENV}")
        run([sys.executable, "-m", "venv", str(VENV)])
    say("installing tsrrlca and its dependencies into .venv")
    env = {**os.environ, "PATH": f"{swipl.parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    env.pop("PIP_REQUIRE_VIRTUALENV", None)
    pip = [str(venv_python()), "-m", "pip", "--disable-pip-version-check", "-q"]
    run([*pip, "install", "--upgrade", "pip"], env=env)
    # janus-swi compiles against the swipl first on PATH; never reuse a wheel built elsewhere.
    run([*pip, "install", "--no-binary", "janus-swi", "--no-cache-dir", "janus-swi>=1.5"], env=env)
    run([*pip, "install", "-e", f"{ROOT}[test]"], env=env)
    SWIPL_RECORD.write_text(f"{swipl}\n")
    STAMP.write_text(json.dumps(fingerprint))


def setup() -> Path:
    if sys.version_info < (3, 11):  # noqa: UP036 - this file runs before anything is installed
        raise SetupError(f"Python >= 3.11 is needed, this is {sys.version.split()[0]}")
    swipl = find_swipl()
    ensure_venv(swipl)
    if SWIPL_RECORD.read_text().strip() != str(swipl):
        SWIPL_RECORD.write_text(f"{swipl}\n")
    return swipl


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        swipl = setup()
    except SetupError as exc:
        print(f"tsrrlca set-up: {exc}", file=sys.stderr)
        return 2
    if not args or args[0] == "setup":
        say(f"ready: SWI-Prolog {'.'.join(map(str, swipl_version(swipl)))} at {swipl}, venv {VENV}")
        return 0
    bin_dir = VENV / "bin"
    if args[0] == "test":
        cmd = [str(venv_python()), "-m", "pytest", *args[1:]]
    elif args[0] == "tsrrlca":
        cmd = [str(bin_dir / "tsrrlca"), *args[1:]]
    else:
        cmd = [str(bin_dir / "tsrrlca"), *args]
    env = {**os.environ, "VIRTUAL_ENV": str(VENV)}
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    os.chdir(ROOT)
    os.execve(cmd[0], cmd, env)


if __name__ == "__main__":
    sys.exit(main())
