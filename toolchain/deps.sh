#!/usr/bin/env bash
# Installs the Debian packages the build needs, listed in toolchain/packages-*.txt, if missing.
# Usage: toolchain/deps.sh [LIST...]   (default: host). Needs root (or sudo) only to install.
# A list whose file holds a line "# apt-suite: SUITE" is installed from that suite
# (apt-get -t SUITE); for bookworm-backports the apt source is added when the system lacks it.
# With "# apt-exact: yes" too, each package is installed at SUITE's version (NAME=VERSION) and
# its dependencies at apt's usual candidates: -t would prefer SUITE for those as well (for an
# arm64 library that means upgrading the host's systemd to keep the multiarch copies equal).
# With "# apt-unpack: DIR" instead, the packages are not installed but downloaded at SUITE's
# version and unpacked into DIR (for a -dev package that cannot be installed beside the host's):
# its pkg-config files are pointed at DIR and its dangling library links at the installed
# libraries they name (DIR/.versions records what is there).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
lists=("${@:-host}")

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
updated=0
aptUpdate() {
  [ "$updated" -eq 1 ] && return 0
  $sudo apt-get update -qq
  updated=1
}

# Adds deb.debian.org's SUITE to apt's sources unless some source already names it.
ensureSuite() {
  local suite=$1
  if grep -rqs -- "$suite" /etc/apt/sources.list /etc/apt/sources.list.d/; then return 0; fi
  echo "deps.sh: enabling $suite"
  printf 'Types: deb\nURIs: http://deb.debian.org/debian\nSuites: %s\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' \
    "$suite" | $sudo tee "/etc/apt/sources.list.d/$suite.sources" >/dev/null
  updated=0
}

# Debian multiarch: a list naming NAME:ARCH packages (the cross list's arm64 libraries) needs
# ARCH known to dpkg before apt can see them; adding one forces a fresh apt-get update.
for list in "${lists[@]}"; do
  archs=$(sed -n 's/^[^#[:space:]][^[:space:]]*:\([a-z0-9]*\).*/\1/p' "$here/packages-$list.txt" \
    2>/dev/null | sort -u)
  for arch in $archs; do
    [ "$arch" = "$(dpkg --print-architecture)" ] && continue
    dpkg --print-foreign-architectures | grep -qx "$arch" && continue
    echo "deps.sh: adding architecture $arch"
    $sudo dpkg --add-architecture "$arch"
    updated=0
  done
done

for list in "${lists[@]}"; do
  file="$here/packages-$list.txt"
  [ -f "$file" ] || { echo "deps.sh: no package list $file" >&2; exit 2; }
  suite=$(sed -n 's/^# *apt-suite: *\([^ ]*\).*/\1/p' "$file" | head -n 1)
  want=()
  while read -r pkg _; do
    [ -z "$pkg" ] || [ "${pkg:0:1}" = "#" ] && continue
    want+=("$pkg")
  done <"$file"

  exact=$(sed -n 's/^# *apt-exact: *\(yes\).*/\1/p' "$file" | head -n 1)
  unpackDir=$(sed -n 's/^# *apt-unpack: *\([^ ]*\).*/\1/p' "$file" | head -n 1)
  if [ -n "$suite" ] && { [ -n "$exact" ] || [ -n "$unpackDir" ]; }; then
    ensureSuite "$suite"
    # The suite's version of each package (apt-cache madison: "NAME | VERSION | URL SUITE/...").
    versions=()
    for pkg in "${want[@]}"; do
      v=$(apt-cache madison "$pkg" 2>/dev/null | awk -F' [|] ' -v s=" $suite/" \
        'index($3, s) {print $2; exit}')
      if [ -z "$v" ]; then
        aptUpdate
        v=$(apt-cache madison "$pkg" 2>/dev/null | awk -F' [|] ' -v s=" $suite/" \
          'index($3, s) {print $2; exit}')
      fi
      [ -n "$v" ] || { echo "deps.sh: $suite has no $pkg (list $file)" >&2; exit 2; }
      versions+=("$pkg=$v")
    done
  fi
  if [ -n "$unpackDir" ]; then
    [ -n "$suite" ] || { echo "deps.sh: $file: apt-unpack needs apt-suite" >&2; exit 2; }
    stamp=$(printf '%s\n' "${versions[@]}")
    [ "$(cat "$unpackDir/.versions" 2>/dev/null)" = "$stamp" ] && continue
    echo "deps.sh: unpacking ${versions[*]} into $unpackDir"
    tmp=$(mktemp -d)
    (cd "$tmp" && $sudo apt-get -q -o APT::Sandbox::User=root download "${versions[@]}" >/dev/null)
    $sudo rm -rf "$unpackDir"
    $sudo mkdir -p "$unpackDir"
    for deb in "$tmp"/*.deb; do $sudo dpkg-deb -x "$deb" "$unpackDir"; done
    rm -rf "$tmp"
    while IFS= read -r -d '' pc; do
      $sudo sed -i "s|^prefix=/usr\$|prefix=$unpackDir/usr|" "$pc"
    done < <(find "$unpackDir" -name '*.pc' -print0)
    while IFS= read -r -d '' link; do
      installed="/${link#"$unpackDir"/}"
      installed="$(dirname "$installed")/$(readlink "$link")"
      [ -e "$installed" ] && $sudo ln -sfn "$installed" "$link"
    done < <(find "$unpackDir" -xtype l -print0)
    printf '%s\n' "$stamp" | $sudo tee "$unpackDir/.versions" >/dev/null
    continue
  fi

  missing=()
  for pkg in "${want[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done
  [ ${#missing[@]} -eq 0 ] && continue

  target=()
  if [ -n "$exact" ]; then
    for i in "${!want[@]}"; do
      for m in "${!missing[@]}"; do
        [ "${missing[$m]}" = "${want[$i]}" ] && missing[m]=${versions[$i]}
      done
    done
  elif [ -n "$suite" ]; then
    ensureSuite "$suite"
    target=(-t "$suite")
  fi
  echo "deps.sh: installing ${missing[*]}${suite:+ (from $suite)}"
  aptUpdate
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
    "${target[@]}" "${missing[@]}" >/dev/null
done
