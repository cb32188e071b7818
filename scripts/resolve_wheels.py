"""The extension's wheel list, resolved by pip for every platform and Python Blender runs on.

    python scripts/resolve_wheels.py            # print the resolved list
    python scripts/resolve_wheels.py --check    # exit 1 when blender_manifest.toml's `wheels` differ
    python scripts/resolve_wheels.py --write    # rewrite the manifest's `wheels` list

For each target (linux-x64, windows-x64, macos-arm64) x (Python 3.11 for Blender 4.2-4.5, 3.13
for Blender 5.x) pip's resolver is run on the run-time pins of ``requirements/blender45.txt`` or
``blender53.txt`` (``pip install --dry-run --report``), so every dependency of a dependency is in
(a hand-written list once missed cloudpickle, which joblib needs). The wheels of all targets are
united, minus what Blender ships itself (numpy). Packages the pins do not name (joblib, ...) are
held at the version the manifest lists, so the set does not drift when PyPI publishes a new
release; ``--upgrade`` lets them move. Results are cached in ``build/wheel-resolution/``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MANIFEST = ROOT / "blender_manifest.toml"
CACHE = ROOT / "build" / "wheel-resolution"
WHEEL_NAME = re.compile(r"^(?P<name>[^-]+)-(?P<version>[^-]+)-(?P<py>[^-]+)-(?P<abi>[^-]+)-(?P<plat>[^-]+)\.whl$")
# Blender platform -> the pip platform tags its wheels may carry (Blender 4.2+ needs glibc 2.28,
# macOS 11; pip counts older macOS versions in under the newest tag given, and opencv's arm64 wheel is 13.0).
PLATFORM_TAGS = {
    "linux-x64": ("manylinux_2_17_x86_64", "manylinux2014_x86_64"),
    "windows-x64": ("win_amd64",),
    "macos-arm64": ("macosx_13_0_arm64",),
}
PLATFORM_OF_TAG = (("manylinux", "linux-x64"), ("win_amd64", "windows-x64"), ("macosx", "macos-arm64"))
REQUIREMENTS_OF_PYTHON = {"3.11": "blender45.txt", "3.13": "blender53.txt"}
# Blender bundles numpy (and its build of Blender is linked against it): a wheel would shadow it.
BLENDER_SHIPS = {"numpy"}
NOT_RUNTIME = {"bpy"}           # in the requirements files for the test environments only


def normalise(name: str) -> str:
    """PyPI's normal form of a project name (``scikit_learn`` -> ``scikit-learn``)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def wheel_targets(filename: str) -> set[tuple[str, str]]:
    """The (Blender platform, Python) targets a wheel file serves, e.g. ``{("linux-x64", "3.11")}``."""
    m = WHEEL_NAME.match(filename)
    if m is None:
        raise ValueError(f"{filename} is not a wheel file name")
    plats = {p for tag, p in PLATFORM_OF_TAG if tag in m["plat"]} if m["plat"] != "any" else set(PLATFORM_TAGS)
    pythons = set()
    for py in m["py"].split("."):
        if py in ("py3", "py2.py3") or m["abi"] == "abi3" and py.startswith("cp3"):
            floor = int(py[3:] or 0) if py.startswith("cp3") else 0      # cp37-abi3: 3.7 and newer
            pythons |= {v for v in REQUIREMENTS_OF_PYTHON if int(v.split(".")[1]) >= floor}
        elif py.startswith("cp3"):
            pythons.add(f"3.{py[3:]}")
    return {(p, v) for p in plats for v in pythons if v in REQUIREMENTS_OF_PYTHON}


def runtime_requirements(python: str) -> list[str]:
    """The run-time pins for ``python``'s Blender (numpy included: it constrains the others)."""
    text = (ROOT / "requirements" / REQUIREMENTS_OF_PYTHON[python]).read_text()
    lines = [line.split("#")[0].strip() for line in text.splitlines()]
    return [line for line in lines if line and normalise(re.split(r"[<>=!~;\[ ]", line)[0]) not in NOT_RUNTIME]


def report_wheels(report: dict) -> list[str]:
    """Wheel file names of a ``pip install --report`` JSON, minus what Blender ships."""
    names = [item["download_info"]["url"].rsplit("/", 1)[-1] for item in report["install"]]
    bad = [n for n in names if not n.endswith(".whl")]
    if bad:
        raise ValueError(f"pip chose non-wheel files: {bad}")
    return sorted(n for n in names if normalise(WHEEL_NAME.match(n)["name"]) not in BLENDER_SHIPS)


def resolve_target(platform: str, python: str, constraints: list[str]) -> list[str]:
    """Run pip's resolver for one target; return its wheel file names."""
    with tempfile.TemporaryDirectory() as tmp:
        constraint_file = Path(tmp, "constraints.txt")
        constraint_file.write_text("".join(c + "\n" for c in constraints))
        cmd = [sys.executable, "-m", "pip", "install", "--dry-run", "--ignore-installed", "--quiet",
               "--only-binary=:all:", "--python-version", python, "--implementation", "cp",
               "--target", str(Path(tmp, "target")), "--report", str(Path(tmp, "report.json")),
               "-c", str(constraint_file)]
        for tag in PLATFORM_TAGS[platform]:
            cmd += ["--platform", tag]
        result = subprocess.run(cmd + runtime_requirements(python), capture_output=True, text=True)
        if result.returncode != 0:
            raise RuntimeError(f"pip could not resolve {platform} / Python {python}:\n{result.stderr}")
        return report_wheels(json.loads(Path(tmp, "report.json").read_text()))


def held_versions(manifest_wheels: list[str]) -> list[str]:
    """``name==version`` for the manifest's wheels that no requirements file pins (joblib, ...)."""
    pinned = {normalise(re.split(r"[<>=!~;\[ ]", r)[0]) for v in REQUIREMENTS_OF_PYTHON for r in runtime_requirements(v)}
    held = {(normalise(m["name"]), m["version"]) for m in map(WHEEL_NAME.match, manifest_wheels)}
    return sorted(f"{name}=={version}" for name, version in held if name not in pinned)


def resolve(constraints: list[str]) -> list[str]:
    """The sorted union of the wheels of all targets (cached on the pins and constraints)."""
    targets = [(p, v) for p in PLATFORM_TAGS for v in REQUIREMENTS_OF_PYTHON]
    key_text = json.dumps([targets, constraints, [runtime_requirements(v) for v in REQUIREMENTS_OF_PYTHON]])
    cached = CACHE / (hashlib.sha256(key_text.encode()).hexdigest()[:16] + ".json")
    if cached.is_file():
        return json.loads(cached.read_text())
    with ThreadPoolExecutor(len(targets)) as pool:
        per_target = pool.map(lambda t: resolve_target(*t, constraints), targets)
        wheels = sorted(set().union(*per_target))
    CACHE.mkdir(parents=True, exist_ok=True)
    cached.write_text(json.dumps(wheels, indent=1))
    return wheels


def manifest_wheels(text: str) -> list[str]:
    """Wheel file names of the manifest's ``wheels = [...]``."""
    block = re.search(r"(?ms)^wheels = \[(.*?)^\]", text)
    return [Path(entry).name for entry in re.findall(r'"([^"]+)"', block[1])] if block else []


def diff(manifest: list[str], resolved: list[str]) -> list[str]:
    """Messages for each wheel in one list and not the other; empty when they agree."""
    missing, extra = sorted(set(resolved) - set(manifest)), sorted(set(manifest) - set(resolved))
    return ([f"missing from manifest: {w}" for w in missing]
            + [f"in manifest but not resolved: {w}" for w in extra])


def with_wheels(text: str, wheels: list[str]) -> str:
    """The manifest ``text`` with its ``wheels`` list replaced (the comment above it is kept)."""
    listing = "wheels = [\n" + "".join(f'  "./wheels/{w}",\n' for w in wheels) + "]"
    return re.sub(r"(?ms)^wheels = \[.*?^\]", lambda _: listing, text, count=1)


def check(upgrade: bool = False) -> list[str]:
    """Resolve and compare with the manifest: the diff messages (empty when it is up to date)."""
    listed = manifest_wheels(MANIFEST.read_text())
    return diff(listed, resolve([] if upgrade else held_versions(listed)))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="exit 1 when the manifest's wheels differ")
    mode.add_argument("--write", action="store_true", help="rewrite the manifest's wheels list")
    parser.add_argument("--upgrade", action="store_true", help="let unpinned dependencies move to new releases")
    args = parser.parse_args(argv)

    text = MANIFEST.read_text()
    listed = manifest_wheels(text)
    try:
        resolved = resolve([] if args.upgrade else held_versions(listed))
    except RuntimeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.write:
        MANIFEST.write_text(with_wheels(text, resolved))
        print(f"wrote {len(resolved)} wheels to {MANIFEST.name}" + "".join(f"\n  {m}" for m in diff(listed, resolved)))
    elif args.check:
        messages = diff(listed, resolved)
        if messages:
            print(f"{MANIFEST.name}: wheels differ from pip's resolution (fix: python scripts/resolve_wheels.py --write)",
                  *messages, sep="\n  ", file=sys.stderr)
            return 1
        print(f"{MANIFEST.name}: {len(listed)} wheels, as resolved")
    else:
        print("\n".join(resolved))
    return 0


if __name__ == "__main__":
    sys.exit(main())
