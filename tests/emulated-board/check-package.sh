#!/usr/bin/env bash
# Makes the arm64 Debian package of a cross build with cpack and checks it the way dpkg and a
# robot will see it: the control fields (name, version, architecture, the shared libraries'
# packages from dpkg-shlibdeps), the files a robot needs where board/README.md says they go,
# the conffiles, maintainer scripts that parse, and the unit file through systemd-analyze.
#
# Usage: check-package.sh BUILD_DIR VERSION    (the ctest test package_deb; exit 0 on pass)
set -euo pipefail
build=$1 version=$2
deb="$build/syclop_${version}_arm64.deb"
die() {
  echo "check-package: FAILED: $*" >&2
  exit 1
}

rm -f "$deb"
(cd "$build" && cpack -G DEB) >"$build/cpack.log" 2>&1 ||
  { tail -n 20 "$build/cpack.log" >&2; die "cpack failed (log: $build/cpack.log)"; }
[ -f "$deb" ] || die "cpack wrote no $deb (log: $build/cpack.log)"

field() { dpkg-deb --field "$deb" "$1"; }
[ "$(field Package)" = syclop ] || die "Package is '$(field Package)'"
[ "$(field Version)" = "$version" ] || die "Version is '$(field Version)', not $version"
[ "$(field Architecture)" = arm64 ] || die "Architecture is '$(field Architecture)'"
depends=$(field Depends)
depNames=$(sed 's/ *([^)]*)//g; s/, */\n/g' <<<"$depends")
# libcairo2: the packaged `syclop` draws the printable targets (`syclop targets`) with it.
for lib in libc6 libstdc++6 libgpiod3 libsystemd0 libpng16-16 libtomlplusplus3 libcairo2 adduser; do
  grep -qxF "$lib" <<<"$depNames" || die "Depends lacks $lib: $depends"
done

contents=$(dpkg-deb --contents "$deb" | awk '{print $6}' | sed 's|^\./|/|')
for path in /usr/bin/syclopd /usr/bin/syclop /usr/bin/syclop-decode \
  /lib/systemd/system/syclopd.service /lib/systemd/network/80-can0.network \
  /lib/systemd/network/80-can0.link /lib/udev/rules.d/90-syclop-camera.rules \
  /etc/syclop/syclopd.toml /etc/syclop/sensors/syclop-paper.toml \
  /etc/syclop/maps/paper-lab/landmarks.csv /etc/syclop/maps/paper-lab/scene.obj \
  /etc/syclop/maps/paper-lab/base.bin /usr/share/doc/syclop/can/syclop.dbc \
  /usr/share/doc/syclop/board/README.md /usr/share/doc/syclop/raspberrypi/README.md; do
  grep -qx "$path" <<<"$contents" || die "the package has no $path"
done

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
dpkg-deb --control "$deb" "$tmp/DEBIAN"
dpkg-deb -x "$deb" "$tmp/root"
for f in $(cat "$tmp/DEBIAN/conffiles"); do
  [ -f "$tmp/root$f" ] || die "conffile $f is not in the package"
done
for f in $(find "$tmp/root/etc" -type f | sed "s|^$tmp/root||"); do
  grep -qx "$f" "$tmp/DEBIAN/conffiles" || die "$f is under /etc but not a conffile"
done
for script in postinst prerm postrm; do
  [ -x "$tmp/DEBIAN/$script" ] || die "no executable $script"
  sh -n "$tmp/DEBIAN/$script" || die "$script does not parse"
done
for prog in syclopd syclop syclop-decode; do
  file=$tmp/root/usr/bin/$prog
  readelf -h "$file" | grep -q AArch64 || die "/usr/bin/$prog is not an arm64 program"
done
cmp -s "$tmp/root/etc/syclop/maps/paper-lab/base.bin" "$build/board/paper-lab.base" ||
  die "the package's base.bin is not the one the build made"
# The unit as systemd reads it, with ExecStart pointed at the unpacked program (verify checks
# that it is there and executable; the rest of the host stands in for the robot's system).
if command -v systemd-analyze >/dev/null && [ -d /lib/systemd/system ]; then
  sed "s|=/usr/bin/syclopd |=$tmp/root/usr/bin/syclopd |" \
    "$tmp/root/lib/systemd/system/syclopd.service" >"$tmp/syclopd.service"
  grep -q "^ExecStart=$tmp/root/usr/bin/syclopd " "$tmp/syclopd.service" ||
    die "the unit's ExecStart does not start /usr/bin/syclopd"
  SYSTEMD_LOG_LEVEL=warning systemd-analyze verify "$tmp/syclopd.service" >"$tmp/verify.log" 2>&1 ||
    { cat "$tmp/verify.log" >&2; die "systemd-analyze verify syclopd.service"; }
  [ ! -s "$tmp/verify.log" ] || { cat "$tmp/verify.log" >&2; die "systemd-analyze warns"; }
  # The unit's exposure as systemd rates it (issue: at most 1.5), without and with the UDP
  # stream's drop-in, which must still parse.
  exposure=$(systemd-analyze security --offline=yes "$tmp/syclopd.service" 2>&1 |
    sed -n 's/.*Overall exposure level for syclopd.service: \([0-9.]*\).*/\1/p')
  [ -n "$exposure" ] || die "systemd-analyze security gave no exposure level"
  awk -v e="$exposure" 'BEGIN { exit !(e <= 1.5) }' ||
    die "syclopd.service exposure $exposure (systemd-analyze security), above 1.5"
  dropIn=$tmp/root/usr/share/doc/syclop/examples/udp-output.conf
  [ -f "$dropIn" ] || die "the package has no udp-output.conf drop-in"
  cat "$tmp/syclopd.service" "$dropIn" >"$tmp/syclopd-udp.service"
  grep -q '^RestrictAddressFamilies=AF_INET AF_INET6$' "$tmp/syclopd-udp.service" ||
    die "udp-output.conf does not open AF_INET and AF_INET6"
  SYSTEMD_LOG_LEVEL=warning systemd-analyze verify "$tmp/syclopd-udp.service" >"$tmp/verify.log" 2>&1 ||
    { cat "$tmp/verify.log" >&2; die "systemd-analyze verify with udp-output.conf"; }
  echo "check-package: syclopd.service exposure $exposure (systemd-analyze security)"
fi
echo "check-package: $(basename "$deb"): $(du -k "$deb" | cut -f1) KiB, $(wc -l <<<"$contents") \
entries; Depends: $depends"
