#!/usr/bin/env bash
# The LDraw parts library, LeoCAD and a virtual X server, for importing models with parts beyond
# the brick catalogue and for the tests that render models in LeoCAD. Optional: without them the
# project works and those tests skip. Called by scripts/bootstrap.sh; fast no-op when installed.
#
# As root on Debian: adds the 'non-free' component to the Debian entries of the apt sources where
# it is missing (ldraw-parts lives there; both the deb822 file sources.list.d/debian.sources and a
# classic sources.list are handled), then installs the missing packages. Never fails: when apt
# cannot reach its mirrors it warns and returns 0.
#
#   bash scripts/ldraw_tools.sh                     # what bootstrap does
#   bash scripts/ldraw_tools.sh add-non-free FILE   # only edit FILE (a .sources or .list file)
#
# For tests: AC_APT_ETC (default /etc/apt), AC_APT_GET (apt-get), AC_DPKG_QUERY (dpkg-query),
# AC_AS_ROOT=1 (act as root) and AC_OS_RELEASE (/etc/os-release) replace the real ones.
set -uo pipefail

LDRAW_PKGS=(ldraw-parts leocad xvfb libgl1-mesa-dri xauth)
APT_ETC="${AC_APT_ETC:-/etc/apt}"
APT_GET="${AC_APT_GET:-apt-get}"
DPKG_QUERY="${AC_DPKG_QUERY:-dpkg-query}"
OS_RELEASE="${AC_OS_RELEASE:-/etc/os-release}"

say() { printf '[bootstrap] %s\n' "$*" >&2; }

# Add non-free to every entry of FILE whose URI is a Debian archive and whose components lack it;
# prints "changed" or "unchanged". FILE keeps its owner and mode (rewritten in place).
add_non_free() {
  local file="$1" tmp
  [ -f "$file" ] || { echo "unchanged"; return 0; }
  tmp="$(mktemp)"
  case "$file" in
    *.sources)  # deb822: stanzas separated by blank lines; Components: main contrib ...
      awk '
        function flush(   i, debian) {
          if (n == 0) return
          debian = 0
          for (i = 1; i <= n; i++) if (lines[i] ~ /^URIs:/ && lines[i] ~ /debian/) debian = 1
          for (i = 1; i <= n; i++) {
            if (debian && lines[i] ~ /^Components:/ && lines[i] !~ /[[:space:]]non-free([[:space:]]|$)/)
              lines[i] = lines[i] " non-free"
            print lines[i]
          }
          n = 0
        }
        /^[[:space:]]*$/ { flush(); print; next }
        { lines[++n] = $0 }
        END { flush() }
      ' "$file" > "$tmp" ;;
    *)  # one-line style: deb [options] URI suite component...
      awk '
        /^[[:space:]]*deb(-src)?[[:space:]]/ && /debian/ && $0 !~ /[[:space:]]non-free([[:space:]]|$)/ {
          sub(/[[:space:]]*$/, ""); print $0 " non-free"; next
        }
        { print }
      ' "$file" > "$tmp" ;;
  esac
  if cmp -s "$file" "$tmp"; then
    echo "unchanged"
  else
    cat "$tmp" > "$file" && echo "changed"
  fi
  rm -f "$tmp"
}

ensure_ldraw_tools() {
  command -v "$DPKG_QUERY" >/dev/null 2>&1 || { say "note: not a Debian system; for foreign LDraw parts install an LDraw parts library (set LDRAWDIR) and LeoCAD"; return 0; }
  local missing=() pkg
  for pkg in "${LDRAW_PKGS[@]}"; do
    "$DPKG_QUERY" -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  local root=0
  if [ "${AC_AS_ROOT:-}" = 1 ] || [ "$(id -u)" = 0 ]; then root=1; fi
  if [ $root = 0 ] || ! command -v "$APT_GET" >/dev/null 2>&1; then
    say "note: optional packages missing: ${missing[*]} (LDraw parts library, LeoCAD; the tests that need them skip)"
    say "      install them with: sudo apt-get install -y ${missing[*]}  (ldraw-parts is in Debian's non-free component)"
    return 0
  fi
  if grep -qsi '^ID=debian' "$OS_RELEASE"; then
    local f
    for f in "$APT_ETC/sources.list.d/debian.sources" "$APT_ETC/sources.list"; do
      if [ -f "$f" ] && [ "$(add_non_free "$f")" = changed ]; then
        say "added the 'non-free' component to $f (for ldraw-parts)"
      fi
    done
  fi
  say "installing ${missing[*]} (LDraw parts library, LeoCAD, virtual X server)"
  export DEBIAN_FRONTEND=noninteractive
  local opts=(-o Acquire::Retries=1 -o Acquire::http::Timeout=30 -o Acquire::https::Timeout=30)
  if ! "$APT_GET" "${opts[@]}" update -qq >/dev/null 2>&1; then
    say "warning: apt-get update failed (no network?); ${missing[*]} not installed: the tests that need them skip"
    return 0
  fi
  if ! "$APT_GET" "${opts[@]}" install -y -qq --no-install-recommends "${missing[@]}" >/dev/null 2>&1; then
    say "warning: could not install ${missing[*]}; the tests that need them skip"
    return 0
  fi
  return 0
}

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
  case "${1:-}" in
    add-non-free) add_non_free "$2" ;;
    "") ensure_ldraw_tools ;;
    *) say "usage: $0 [add-non-free FILE]"; exit 2 ;;
  esac
fi
