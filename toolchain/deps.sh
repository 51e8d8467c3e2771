#!/usr/bin/env bash
# Installs the Debian packages the build needs, listed in toolchain/packages-*.txt, if missing.
# Usage: toolchain/deps.sh [LIST...]   (default: host). Needs root (or sudo) only to install.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
lists=("${@:-host}")

want=()
for list in "${lists[@]}"; do
  file="$here/packages-$list.txt"
  [ -f "$file" ] || { echo "deps.sh: no package list $file" >&2; exit 2; }
  while read -r pkg _; do
    [ -z "$pkg" ] || [ "${pkg:0:1}" = "#" ] && continue
    want+=("$pkg")
  done <"$file"
done

missing=()
for pkg in "${want[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
[ ${#missing[@]} -eq 0 ] && exit 0

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "deps.sh: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
