#!/usr/bin/env bash
# Makes the emulated board's kernel and initramfs from Debian's arm64 packages, at test time.
#
# Usage: make-initramfs.sh --cache DIR --out DIR [--module NAME]... [--program FILE]...
#                          [--file SRC:DEST]...
#   --cache DIR     downloaded .debs and the unpacked kernel package (kept between runs)
#   --out DIR       gets vmlinuz, initrd.cpio and kernel-version
#   --module NAME   a kernel module to include, with everything modules.dep says it needs
#   --program FILE  an arm64 program for /usr/bin, with its shared libraries and their loader
#   --libs-for FILE only the shared libraries and loader of an arm64 program that arrives another
#                   way (syclopd, from the package the guest installs)
#   --file SRC:DEST any other file (DEST is a path inside the initramfs, e.g. /init)
#   --deb PKG[/SUITE] a Debian arm64 package unpacked into the initramfs as dpkg would lay it out
#                   (without its documentation), apt's candidate or SUITE's version; the shared
#                   libraries its programs and libraries need come from the --deb packages first,
#                   then from the host's arm64 multiarch ones (a library in neither is an error
#                   naming it: add the package that ships it)
# The packages are apt's candidates for linux-image-arm64:arm64 and busybox-static:arm64 (and the
# --deb ones), fetched with apt-get download (so verified against the archive's signed lists);
# nothing is prebuilt.
set -euo pipefail

die() {
  echo "make-initramfs: $*" >&2
  exit 1
}

cache="" out="" modules=() programs=() libsFor=() files=() debs=()
while [ $# -gt 0 ]; do
  case $1 in
    --cache) cache=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --module) modules+=("$2"); shift 2 ;;
    --program) programs+=("$2"); shift 2 ;;
    --libs-for) libsFor+=("$2"); shift 2 ;;
    --file) files+=("$2"); shift 2 ;;
    --deb) debs+=("$2"); shift 2 ;;
    *) die "unknown argument '$1' (see the header of $0)" ;;
  esac
done
[ -n "$cache" ] && [ -n "$out" ] || die "--cache and --out are required"
for tool in apt-get apt-cache dpkg-deb depmod cpio readelf; do
  command -v "$tool" >/dev/null || die "'$tool' not found: run toolchain/deps.sh cross board"
done
dpkg --print-foreign-architectures | grep -qx arm64 ||
  die "dpkg does not know the arm64 architecture: run toolchain/deps.sh cross board"
mkdir -p "$cache" "$out"
cache=$(cd "$cache" && pwd)
out=$(cd "$out" && pwd)

# One apt-cache call names every package and version (apt rebuilds its cache on each call, which
# takes seconds): busybox-static's candidate, and the kernel image package with the exact version
# that the linux-image-arm64 metapackage's candidate depends on.
info=$(apt-cache show --no-all-versions linux-image-arm64:arm64 busybox-static:arm64) ||
  die "apt knows no linux-image-arm64:arm64 or busybox-static:arm64 (run toolchain/deps.sh cross)"
read -r image imageVersion < <(sed -n \
  's/^Depends: .*\(linux-image-[0-9][^ ,]*-arm64\) (= \([^)]*\)).*/\1 \2/p' <<<"$info")
busyboxVersion=$(awk '/^Package: busybox-static$/ {p = 1} p && /^Version:/ {print $2; exit}' \
  <<<"$info")
[ -n "${image:-}" ] && [ -n "${imageVersion:-}" ] ||
  die "cannot tell which kernel package linux-image-arm64:arm64 depends on"
[ -n "$busyboxVersion" ] || die "no candidate version of busybox-static:arm64"

# fetch PKG VERSION: prints the path of PKG:arm64 VERSION's .deb in the cache, downloading it once.
fetch() {
  local pkg=$1 version=$2 deb
  deb="$cache/${pkg}_${version//:/%3a}_arm64.deb"
  if [ ! -s "$deb" ]; then
    echo "make-initramfs: downloading $pkg:arm64 $version" >&2
    (cd "$cache" && timeout 300 apt-get -q -o APT::Sandbox::User=root download \
      "$pkg:arm64=$version" >/dev/null) || die "apt-get download $pkg:arm64=$version failed"
  fi
  [ -s "$deb" ] || die "apt-get download did not write $deb"
  echo "$deb"
}

kernelDeb=$(fetch "$image" "$imageVersion")
kernelRoot="$cache/$(basename "$kernelDeb" .deb)"
if [ ! -f "$kernelRoot/.unpacked" ]; then
  rm -rf "$kernelRoot"
  dpkg-deb -x "$kernelDeb" "$kernelRoot"
  touch "$kernelRoot/.unpacked"
fi
vmlinuz=$(find "$kernelRoot/boot" -name 'vmlinuz-*' | head -n 1)
[ -n "$vmlinuz" ] || die "no boot/vmlinuz-* in $kernelDeb"
kver=${vmlinuz##*/vmlinuz-}
modDir=$(find "$kernelRoot" -maxdepth 3 -type d -path "*/modules/$kver" | head -n 1)
[ -n "$modDir" ] || die "no lib/modules/$kver in $kernelDeb"
modBase=${modDir%/lib/modules/$kver}
[ -f "$modDir/modules.dep" ] || depmod -b "$modBase" "$kver"

stage="$out/initramfs"
rm -rf "$stage"
mkdir -p "$stage"/{bin,sbin,usr/bin,usr/sbin,dev,proc,sys,tmp,run,lib/aarch64-linux-gnu}
mkdir -p "$stage/lib/modules/$kver"

# busybox: one static binary; /init makes its applet links at boot.
busyboxRoot="$cache/busybox-static"
rm -rf "$busyboxRoot"
dpkg-deb -x "$(fetch busybox-static "$busyboxVersion")" "$busyboxRoot"
install -m 0755 "$busyboxRoot/bin/busybox" "$stage/bin/busybox"

# Kernel modules: each wanted one and, from modules.dep, what it needs; then a modules.dep of the
# initramfs's own so that busybox modprobe loads them in order.
declare -A modLine=()
while IFS= read -r line; do
  name=${line%%:*}
  name=${name##*/}
  name=${name%%.ko*}
  modLine[${name//-/_}]=$line
done <"$modDir/modules.dep"
for mod in "${modules[@]}"; do
  line=${modLine[${mod//-/_}]:-}
  [ -n "$line" ] || die "module '$mod' is not in $image"
  for path in ${line%%:*} ${line#*:}; do
    mkdir -p "$stage/lib/modules/$kver/$(dirname "$path")"
    case $path in
      *.ko) cp "$modDir/$path" "$stage/lib/modules/$kver/$path" ;;
      *.ko.xz) xz -dc "$modDir/$path" >"$stage/lib/modules/$kver/${path%.xz}" ;;
      *.ko.zst) zstd -qdc "$modDir/$path" >"$stage/lib/modules/$kver/${path%.zst}" ;;
      *) die "unexpected module file $path" ;;
    esac
  done
done
for f in modules.builtin modules.builtin.modinfo modules.order; do
  [ -f "$modDir/$f" ] && cp "$modDir/$f" "$stage/lib/modules/$kver/"
done
depmod -b "$stage" "$kver" 2>/dev/null || depmod -b "$stage" "$kver"

# Shared libraries: the Debian arm64 (multiarch) ones first, as on a Raspberry Pi running Debian;
# the cross compiler's runtime only for what multiarch lacks.
# The --deb packages' own libraries, already in the initramfs, come before both.
debLibDirs=("$stage/usr/lib/aarch64-linux-gnu" "$stage/lib/aarch64-linux-gnu")
libDirs=(/lib/aarch64-linux-gnu /usr/lib/aarch64-linux-gnu /usr/aarch64-linux-gnu/lib)
declare -A copied=()
copyLibs() {
  local elf=$1 lib dir found runpath
  # A RUNPATH (systemd's programs: /usr/lib/systemd) is searched first, inside the initramfs.
  runpath=$(readelf -d "$elf" | sed -n 's/.*(RUNPATH).*\[\(.*\)\]/\1/p' | tr ':' ' ')
  for lib in $(readelf -d "$elf" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p'); do
    [ -n "${copied[$lib]:-}" ] && continue
    copied[$lib]=1
    found=""
    for dir in $runpath "${debLibDirs[@]}"; do
      case $dir in "$stage"/*) ;; *) dir=$stage$dir ;; esac
      if [ -e "$dir/$lib" ]; then found="$dir/$lib"; break; fi
    done
    if [ -n "$found" ]; then
      copyLibs "$found"
      continue
    fi
    for dir in "${libDirs[@]}"; do
      if [ -e "$dir/$lib" ]; then found="$dir/$lib"; break; fi
    done
    [ -n "$found" ] || die "$(basename "$elf") needs $lib, found in none of ${libDirs[*]} nor the --deb packages"
    cp -L "$found" "$stage/lib/aarch64-linux-gnu/$lib"
    copyLibs "$found"
  done
}
# copyProgramLibs ELF: its shared libraries and its loader.
copyProgramLibs() {
  local prog=$1 interp found dir
  readelf -h "$prog" | grep -q 'AArch64' || die "$prog is not an arm64 program"
  copyLibs "$prog"
  interp=$(readelf -l "$prog" | sed -n 's/.*Requesting program interpreter: \(.*\)\]/\1/p')
  if [ -n "$interp" ] && [ ! -e "$stage$interp" ]; then
    found=""
    for dir in "${libDirs[@]}"; do
      if [ -e "$dir/$(basename "$interp")" ]; then found="$dir/$(basename "$interp")"; break; fi
    done
    [ -n "$found" ] || die "no $interp for $prog"
    mkdir -p "$stage$(dirname "$interp")"
    cp -L "$found" "$stage$interp"
  fi
}
# --deb packages: unpacked into the initramfs first, so that their libraries are found there.
debRoots=()
for spec in "${debs[@]}"; do
  pkg=${spec%%/*} suite=""
  [ "$pkg" != "$spec" ] && suite=${spec#*/}
  version=$(apt-cache show --no-all-versions "$pkg:arm64${suite:+/$suite}" 2>/dev/null |
    awk '/^Version:/ {print $2; exit}')
  [ -n "$version" ] || die "apt knows no $pkg:arm64${suite:+ in $suite} (run toolchain/deps.sh cross board)"
  debRoot="$cache/deb-${pkg}_$version"
  if [ ! -f "$debRoot/.unpacked" ]; then
    rm -rf "$debRoot"
    dpkg-deb -x "$(fetch "$pkg" "$version")" "$debRoot"
    # Documentation only costs the emulated CPU the time to read it.
    rm -rf "$debRoot"/usr/share/{doc,man,lintian,bug}
    touch "$debRoot/.unpacked"
  fi
  (cd "$debRoot" && find . -mindepth 1 ! -name .unpacked | cpio -pdm --quiet "$stage")
  debRoots+=("$debRoot")
done
for debRoot in "${debRoots[@]}"; do
  while IFS= read -r -d '' elf; do
    readelf -h "$elf" 2>/dev/null | grep -q 'AArch64' && copyProgramLibs "$elf"
  done < <(find "$debRoot" -type f -print0)
done

for prog in "${programs[@]}"; do
  [ -f "$prog" ] || die "program $prog does not exist (is the cross-arm64 preset built?)"
  install -m 0755 "$prog" "$stage/usr/bin/$(basename "$prog")"
  copyProgramLibs "$prog"
done
for prog in "${libsFor[@]}"; do
  [ -f "$prog" ] || die "program $prog does not exist"
  copyProgramLibs "$prog"
done

for spec in "${files[@]}"; do
  src=${spec%%:*} dest=${spec#*:}
  [ -f "$src" ] || die "file $src does not exist"
  mkdir -p "$stage$(dirname "$dest")"
  cp "$src" "$stage$dest"
  case $dest in /init | *.sh) chmod 0755 "$stage$dest" ;; esac
done
[ -x "$stage/init" ] || die "no executable /init given (--file SRC:/init)"

# Uncompressed: the emulated CPU would spend longer inflating it than reading it.
(cd "$stage" && find . -mindepth 1 | LC_ALL=C sort | cpio -o -H newc -R 0:0 --quiet) \
  >"$out/initrd.cpio"
cp "$vmlinuz" "$out/vmlinuz"
echo "$kver" >"$out/kernel-version"
echo "make-initramfs: $image ($kver), $(du -k "$out/initrd.cpio" | cut -f1) KiB initramfs" >&2
