"""Build the installable extension zip(s): fetch the manifest's wheels, validate, build.

    python scripts/build_extension.py [--out build/extension] [--platform linux-x64] [--no-resolve-check]

First the manifest's ``wheels`` list is checked against pip's resolution of the pinned run-time
dependencies (``scripts/resolve_wheels.py --check``); the build fails when they differ, so a
dependency of a dependency cannot be left out. ``--no-resolve-check`` skips that (offline work:
the resolution needs PyPI unless it is cached in ``build/wheel-resolution/``).

Wheel file names in ``blender_manifest.toml`` are then the source of truth: each is downloaded from
PyPI with ``pip download --only-binary=:all: --platform ... --python-version ...`` into ``wheels/``.
Then Blender's own extension CLI (shipped inside the bpy wheel) validates and builds, one zip per
platform (``--split-platforms``). Run with the project's environment (it needs bpy installed).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WHEEL_NAME = re.compile(r"^(?P<name>[^-]+)-(?P<version>[^-]+)-(?P<py>[^-]+)-(?P<abi>[^-]+)-(?P<plat>[^-]+)\.whl$")
BLENDER_PLATFORM_OF_TAG = (("manylinux", "linux-x64"), ("win_amd64", "windows-x64"), ("macosx", "macos-arm64"))


def blender_ext_cli() -> Path:
    """Path of ``blender_ext.py`` inside the installed bpy module."""
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        sys.exit("error: bpy is not installed in this Python; run scripts/setup.sh first")
    for location in spec.submodule_search_locations:
        found = sorted(Path(location).glob("*/scripts/addons_core/bl_pkg/cli/blender_ext.py"))
        if found:
            return found[-1]
    sys.exit("error: blender_ext.py not found inside the bpy module")


def wheel_platform(filename: str) -> str | None:
    plat = WHEEL_NAME.match(filename)["plat"]
    return next((p for tag, p in BLENDER_PLATFORM_OF_TAG if tag in plat), None)


def fetch_wheel(filename: str, into: Path) -> None:
    """Download exactly ``filename`` from PyPI (pip picks by tags; the name is then checked)."""
    m = WHEEL_NAME.match(filename)
    if m is None:
        sys.exit(f"error: {filename} is not a wheel file name")
    cmd = [sys.executable, "-m", "pip", "download", "--quiet", "--no-deps", "--only-binary=:all:",
           "-d", str(into), f"{m['name'].replace('_', '-')}=={m['version']}"]
    if m["plat"] != "any":
        python = "3.11" if m["abi"] == "abi3" else f"{m['py'][2]}.{m['py'][3:]}"
        cmd += ["--platform", m["plat"].split(".")[0], "--python-version", python]
    subprocess.run(cmd, check=True)
    if not (into / filename).is_file():
        sys.exit(f"error: PyPI did not give {filename}; update blender_manifest.toml")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "extension")
    parser.add_argument("--platform", action="append",
                        help="only these Blender platforms (linux-x64, windows-x64, macos-arm64); default all")
    parser.add_argument("--no-resolve-check", action="store_true",
                        help="skip comparing the manifest's wheels with pip's resolution (offline)")
    args = parser.parse_args(argv)

    if not args.no_resolve_check:
        import resolve_wheels

        try:
            differences = resolve_wheels.check()
        except RuntimeError as exc:
            sys.exit(f"error: {exc}\n(offline? --no-resolve-check skips this check)")
        if differences:
            sys.exit("error: blender_manifest.toml's wheels differ from pip's resolution"
                     " (fix: python scripts/resolve_wheels.py --write)\n  " + "\n  ".join(differences))

    manifest = tomllib.loads((ROOT / "blender_manifest.toml").read_text())
    platforms = args.platform or manifest["platforms"]
    wheels_dir = ROOT / "wheels"
    wheels_dir.mkdir(exist_ok=True)
    for entry in manifest["wheels"]:
        filename = Path(entry).name
        target_platform = wheel_platform(filename)
        if (target_platform is None or target_platform in platforms) and not (wheels_dir / filename).is_file():
            print(f"fetching {filename}")
            fetch_wheel(filename, wheels_dir)

    data = ROOT / "emotional_avatar" / "data"
    if not (data / "models").is_dir() or not (data / "avatar" / "default_head.npz").is_file():
        sys.exit("error: run-time files missing; run `python -m emotional_avatar setup` first")

    cli = blender_ext_cli()
    subprocess.run([sys.executable, str(cli), "validate", str(ROOT)], check=True)
    stage = stage_sources(manifest, platforms, ROOT / "build" / "stage")
    args.out.mkdir(parents=True, exist_ok=True)
    subprocess.run([sys.executable, str(cli), "build", "--source-dir", str(stage),
                    "--output-dir", str(args.out), "--split-platforms"], check=True)
    for platform in platforms:
        zip_path = args.out / f"{manifest['id']}-{manifest['version']}-{platform.replace('-', '_')}.zip"
        print(f"built {zip_path} ({zip_path.stat().st_size / 1e6:.0f} MB)")
    return 0


def stage_sources(manifest: dict, platforms: list[str], stage: Path) -> Path:
    """A copy of the sources whose manifest lists only ``platforms`` and their wheels.

    ``blender_ext.py build --split-platforms`` builds every platform its manifest names, so a
    partial build (CI needs linux-x64 only) builds from this narrowed copy. Wheels are hard links.
    """
    shutil.rmtree(stage, ignore_errors=True)
    skip = {".git", ".venv", "build", "wheels", "__pycache__", ".pytest_cache"}
    shutil.copytree(ROOT, stage, ignore=lambda folder, names: [n for n in names if n in skip])
    (stage / "wheels").mkdir()
    kept = []
    for entry in manifest["wheels"]:
        name = Path(entry).name
        if wheel_platform(name) in (None, *platforms):
            source = ROOT / "wheels" / name
            if not source.is_file():
                sys.exit(f"error: wheel missing: {name}")
            os.link(source, stage / "wheels" / name)
            kept.append(entry)
    text = (ROOT / "blender_manifest.toml").read_text()
    text = re.sub(r"(?ms)^platforms = \[.*?\]", "platforms = " + json.dumps(platforms), text)
    text = re.sub(r"(?ms)^wheels = \[.*?^\]", "wheels = [\n" + "".join(f'  "{w}",\n' for w in kept) + "]", text)
    (stage / "blender_manifest.toml").write_text(text)
    return stage


if __name__ == "__main__":
    sys.exit(main())
