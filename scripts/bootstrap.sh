#!/usr/bin/env bash
# Make the repository ready to run on a fresh machine; fast no-op when it already is.
#  - checks Python >= 3.11
#  - installs (as root) or names (otherwise) the Debian libraries Open3D needs
#  - as root on Debian, adds the 'non-free' apt component and installs ldraw-parts, leocad, xvfb,
#    libgl1-mesa-dri and xauth when missing (scripts/ldraw_tools.sh; a warning, not a failure, offline)
#  - creates the virtual environment .venv in the repository
#  - installs every package of the monorepo editable, with dev tools, every distribution at the
#    version requirements.lock names (regenerate it with scripts/lock.sh), then checks that the
#    environment matches the lock (scripts/lock_check.py)
# Re-runs pip only when a pyproject.toml, constraints.txt or requirements.lock changed (stamp in .venv).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

say() { printf '[bootstrap] %s\n' "$*" >&2; }

# --- Python ------------------------------------------------------------------------
PY="${PYTHON:-}"
if [ -z "$PY" ]; then
  for cand in python3.11 python3.12 python3.13 python3; do
    if command -v "$cand" >/dev/null 2>&1; then PY="$cand"; break; fi
  done
fi
if [ -z "$PY" ] || ! "$PY" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)' 2>/dev/null; then
  say "error: Python >= 3.11 is required (set PYTHON=/path/to/python3.11)"
  exit 1
fi

# --- Debian libraries for Open3D -----------------------------------------------------
DEB_LIBS=(libgomp1 libusb-1.0-0 libgl1 libegl1)
if command -v dpkg-query >/dev/null 2>&1; then
  missing=()
  for lib in "${DEB_LIBS[@]}"; do
    dpkg-query -W -f='${Status}' "$lib" 2>/dev/null | grep -q "install ok installed" || missing+=("$lib")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
      say "installing Debian libraries for Open3D: ${missing[*]}"
      export DEBIAN_FRONTEND=noninteractive
      apt-get update -qq >/dev/null
      apt-get install -y -qq "${missing[@]}" >/dev/null
    else
      say "error: Open3D needs these Debian packages, which are missing: ${missing[*]}"
      say "       install them with: sudo apt-get install -y ${missing[*]}"
      exit 1
    fi
  fi
else
  say "note: not a Debian system; make sure libgomp, libusb-1.0, libGL and libEGL are installed for Open3D"
fi

# --- LDraw parts library, LeoCAD, virtual X server (optional; never fails the set-up) -----
bash scripts/ldraw_tools.sh || true

# --- virtual environment -----------------------------------------------------------
if [ ! -x .venv/bin/python ]; then
  say "creating .venv with $PY"
  if ! "$PY" -m venv .venv; then
    say "error: '$PY -m venv' failed (on Debian: apt-get install python3-venv)"
    exit 1
  fi
fi
VPY=.venv/bin/python
# reinstall when the package metadata changed or a package is missing (find_spec: without paying
# open3d's 1.5 s import on every run; the full import check below runs after each install)
if [ ! -f requirements.lock ]; then
  say "error: requirements.lock is missing (create it with: bash scripts/lock.sh)"
  exit 1
fi
stamp_src=$(cat pyproject.toml packages/*/pyproject.toml constraints.txt requirements.lock | sha256sum | cut -d' ' -f1)
if [ ! -f .venv/.bootstrap-stamp ] || [ "$(cat .venv/.bootstrap-stamp)" != "$stamp_src" ] \
   || ! "$VPY" -c 'import importlib.util as u, sys; sys.exit(not all(u.find_spec(m) for m in ("assemblycomplete.core", "assemblycomplete.geometry", "assemblycomplete.inference", "assemblycomplete.library", "open3d")))' >/dev/null 2>&1; then
  say "installing packages into .venv (a few minutes on a fresh machine)"
  # pip itself at its locked version, then everything else: requirements.lock pins every
  # distribution (direct and transitive), so a fresh machine gets the environment the tables
  # in results/ were made with
  "$VPY" -m pip install -q -c requirements.lock pip 2>&1 | grep -v '^WARNING: Location' >&2 || true
  "$VPY" -m pip install -q -c constraints.txt -c requirements.lock \
    -e packages/core -e packages/geometry -e packages/inference -e packages/library -e packages/env -e packages/agents -e packages/evaluation \
    -e ".[dev]" 2>&1 | grep -v '^WARNING: Location' >&2 || true
  if ! "$VPY" -c 'import assemblycomplete.core, assemblycomplete.geometry, assemblycomplete.inference, assemblycomplete.library, open3d, hydra' 2>/dev/null; then
    say "error: installation failed; see pip's messages above"
    exit 1
  fi
  if ! "$VPY" scripts/lock_check.py requirements.lock; then
    say "error: the installed versions differ from requirements.lock (see above)"
    exit 1
  fi
  echo "$stamp_src" > .venv/.bootstrap-stamp
fi
