#!/usr/bin/env bash
# Build the arm64 sysroot that toolchain/aarch64-linux-gnu.cmake compiles, links and runs tests against.
#
#   toolchain/make-arm64-sysroot.sh DIR          create DIR, or do nothing if it is already up to date
#   toolchain/make-arm64-sysroot.sh --force DIR  rebuild DIR even if its stamp matches
#
# Why a separate tree: `dpkg --add-architecture arm64` plus the arm64 OpenCV -dev packages makes apt
# remove the host's amd64 OpenCV (libgdal & co. are not co-installable), so the target libraries live
# in an extract-only mmdebstrap tree instead (no maintainer scripts run, nothing is executed inside).
#
# The archive is the one the host's apt uses (deb822 /etc/apt/sources.list.d/*.sources or one-line
# /etc/apt/sources.list{,.d/*.list}, entries for this Debian release only), else deb.debian.org.
# Override with VIO_SYSROOT_SUITE=<codename> and VIO_SYSROOT_MIRRORS='deb URI SUITE COMPONENTS|deb ...'.
#
# Idempotent: DIR/.vio-sysroot.stamp holds a hash of the package list, suite and fix-up revision; when it
# matches, the script exits at once. A rebuild goes to DIR.partial and replaces DIR only when complete.
# Needs root for mmdebstrap; re-runs itself through sudo when started as a normal user and hands the
# tree back to that user afterwards (so `make clean` can delete it).
set -euo pipefail

# Exactly what the project links (top-level CMakeLists.txt + drivers), as -dev packages; apt adds
# their dependencies. Keep in step with BUILD in toolchain/install-deps.sh (minus host-only tools).
PACKAGES=(libc6-dev libstdc++-12-dev
          libopencv-core-dev libopencv-imgproc-dev libopencv-video-dev libopencv-features2d-dev
          libopencv-calib3d-dev libopencv-imgcodecs-dev
          libeigen3-dev libgpiod-dev libhidapi-dev libyaml-cpp-dev libgtest-dev libgmock-dev)
# Bump when the fix-ups below change, so existing trees get rebuilt.
FIXUP_REVISION=2
MULTIARCH=aarch64-linux-gnu
STAMP_NAME=.vio-sysroot.stamp

die() { echo "make-arm64-sysroot.sh: $*" >&2; exit 1; }
say() { echo "make-arm64-sysroot.sh: $*"; }

force=0
dir=
for arg in "$@"; do
  case "$arg" in
    --force) force=1 ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    -*) die "unknown option '$arg' (expected --force or a directory)" ;;
    *) [ -z "$dir" ] || die "expected one directory, got '$dir' and '$arg'"; dir=$arg ;;
  esac
done
[ -n "$dir" ] || die "usage: $0 [--force] DIR   (e.g. $0 build/sysroot-arm64)"
dir=$(realpath -m -- "$dir")
[ "$dir" != / ] || die "refusing to use / as the sysroot"

# ---- release and archive ------------------------------------------------------------------------
# shellcheck source=/dev/null
host_id=$(. /etc/os-release 2>/dev/null && echo "${ID:-}")
# shellcheck source=/dev/null
host_codename=$(. /etc/os-release 2>/dev/null && echo "${VERSION_CODENAME:-}")
if [ -n "${VIO_SYSROOT_SUITE:-}" ]; then
  suite=$VIO_SYSROOT_SUITE
elif [ "$host_id" = debian ] && [ -n "$host_codename" ]; then
  suite=$host_codename
else
  suite=bookworm   # the project's reference release (Debian 12)
fi

# Prints one-line "deb [signed-by=K] URI SUITE COMPONENTS" entries of the host's apt sources whose suite
# is $suite, $suite-updates or $suite-security and whose architectures (if restricted) include arm64.
host_mirrors() {
  local files=()
  [ -f /etc/apt/sources.list ] && files+=(/etc/apt/sources.list)
  local f
  for f in /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] && files+=("$f")
  done
  [ ${#files[@]} -gt 0 ] || return 0
  awk -v suite="$suite" '
    function wanted_suite(s) { return s == suite || s == suite "-updates" || s == suite "-security" }
    function arch_ok(a,   n, i, x) { if (a == "") return 1; n = split(a, x, /[ ,]+/)
                                     for (i = 1; i <= n; i++) if (x[i] == "arm64") return 1; return 0 }
    function emit(uri, s, comps, key) {
      if (!wanted_suite(s) || comps == "") return
      line = "deb " (key != "" ? "[signed-by=" key "] " : "") uri " " s " " comps
      if (!(line in seen)) { seen[line] = 1; print line }
    }
    function flush(   nu, ns, u, s, i, j, t, ok) {
      if (types != "") {
        ok = 0; nt = split(types, t, /[ \t]+/); for (i = 1; i <= nt; i++) if (t[i] == "deb") ok = 1
        if (ok && tolower(enabled) != "no" && arch_ok(archs)) {
          nu = split(uris, u, /[ \t]+/); ns = split(suites, s, /[ \t]+/)
          for (i = 1; i <= nu; i++) for (j = 1; j <= ns; j++) if (u[i] != "") emit(u[i], s[j], comps, key)
        }
      }
      types = uris = suites = comps = key = archs = enabled = ""
    }
    FNR == 1 { flush(); deb822 = (FILENAME ~ /\.sources$/) }
    /^[ \t]*#/ { next }
    deb822 && /^[ \t]*$/ { flush(); next }
    deb822 && /^[ \t]/ { next }   # continuation line (e.g. an inline Signed-By key block)
    deb822 {
      field = tolower($0); sub(/:.*/, "", field); val = $0; sub(/^[^:]*:[ \t]*/, "", val); sub(/[ \t]+$/, "", val)
      if (field == "types") types = val; else if (field == "uris") uris = val
      else if (field == "suites") suites = val; else if (field == "components") comps = val
      else if (field == "architectures") archs = val; else if (field == "enabled") enabled = val
      else if (field == "signed-by" && val ~ /^\//) key = val
      next
    }
    $1 == "deb" {
      i = 2; opts = ""
      if ($2 ~ /^\[/) { while (i <= NF) { opts = opts " " $i; if ($i ~ /\]$/) { i++; break } i++ } }
      a = ""; k = ""
      if (match(opts, /arch=[^ \]]+/)) a = substr(opts, RSTART + 5, RLENGTH - 5)
      if (match(opts, /signed-by=[^ \]]+/)) k = substr(opts, RSTART + 10, RLENGTH - 10)
      if (!arch_ok(a)) next
      uri = $i; s = $(i + 1); c = ""
      for (j = i + 2; j <= NF; j++) c = c (c == "" ? "" : " ") $j
      emit(uri, s, c, k)
    }
    END { flush() }
  ' "${files[@]}"
}

mirrors=()
if [ -n "${VIO_SYSROOT_MIRRORS:-}" ]; then
  IFS='|' read -r -a mirrors <<<"$VIO_SYSROOT_MIRRORS"
else
  mapfile -t mirrors < <(host_mirrors)
fi
if [ ${#mirrors[@]} -eq 0 ]; then
  mirrors=("deb http://deb.debian.org/debian $suite main")
  case "$suite" in
    sid|unstable) ;;
    *) mirrors+=("deb http://deb.debian.org/debian $suite-updates main"
                 "deb http://deb.debian.org/debian-security $suite-security main") ;;
  esac
fi

# ---- up to date? --------------------------------------------------------------------------------
# The mirror address is left out of the hash on purpose: another mirror of the same release gives the
# same tree, and a developer switching mirrors should not pay for a rebuild.
want_hash=$({ printf '%s\n' "suite=$suite" "fixup=$FIXUP_REVISION"; printf '%s\n' "${PACKAGES[@]}" | sort; } \
            | sha256sum | cut -d' ' -f1)
stamp_ok() {
  local d=$1
  [ -f "$d/$STAMP_NAME" ] && [ "$(sed -n 's/^hash=//p' "$d/$STAMP_NAME")" = "$want_hash" ] &&
    [ -f "$d/usr/include/opencv4/opencv2/core.hpp" ] && [ -e "$d/lib/$MULTIARCH/libc.so.6" ]
}
if [ $force -eq 0 ] && stamp_ok "$dir"; then
  say "$dir is up to date ($suite, ${#PACKAGES[@]} packages, stamp ${want_hash:0:12})"
  exit 0
fi
# DIR gets replaced wholesale below: never do that to a folder this script did not make.
if [ -e "$dir" ] && [ ! -f "$dir/$STAMP_NAME" ] && [ -n "$(ls -A -- "$dir" 2>/dev/null)" ]; then
  die "$dir exists, is not empty and has no $STAMP_NAME: not a sysroot made by this script;" \
      "remove it yourself or pick another folder"
fi

# ---- privileges ---------------------------------------------------------------------------------
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || die "mmdebstrap needs root: run as root or install sudo"
  say "re-running through sudo (mmdebstrap needs root)"
  again=("$(realpath "$0")")
  [ $force -eq 0 ] || again+=(--force)
  exec sudo --preserve-env=VIO_SYSROOT_SUITE,VIO_SYSROOT_MIRRORS,http_proxy,https_proxy,no_proxy \
    "${again[@]}" "$dir"
fi
for tool in mmdebstrap qemu-aarch64-static; do
  command -v "$tool" >/dev/null || die "'$tool' not found: run toolchain/install-deps.sh --cross"
done
readelf=$(command -v aarch64-linux-gnu-readelf || command -v readelf || true)
[ -n "$readelf" ] || die "no readelf found: run toolchain/install-deps.sh --cross (binutils-aarch64-linux-gnu)"

# ---- build into DIR.partial ---------------------------------------------------------------------
tmp=$dir.partial
rm -rf -- "$tmp"
mkdir -p -- "$(dirname -- "$dir")"
say "creating $dir ($suite arm64, extract-only) from:"
printf '  %s\n' "${mirrors[@]}"
t0=$(date +%s)
# Documentation, man pages and translations are never read by a compiler; dropping them saves ~25%.
# The extract hook (run by mmdebstrap with $1 = the new tree) records name_version_arch of each .deb.
# shellcheck disable=SC2016
mmdebstrap --quiet --mode=root --arch=arm64 --variant=extract --format=directory \
  --include="$(IFS=,; echo "${PACKAGES[*]}")" \
  --dpkgopt='path-exclude=/usr/share/doc/*' --dpkgopt='path-exclude=/usr/share/man/*' \
  --dpkgopt='path-exclude=/usr/share/locale/*' --dpkgopt='path-exclude=/usr/share/info/*' \
  --aptopt='Acquire::Languages "none"' \
  --extract-hook='find "$1/var/cache/apt/archives" -maxdepth 1 -name "*.deb" -printf "%f\n" | sed "s/\.deb\$//" | sort >"$1/.vio-sysroot.packages"' \
  "$suite" "$tmp" "${mirrors[@]}" \
  || die "mmdebstrap failed (see its messages above); nothing was changed in $dir"
say "mmdebstrap took $(( $(date +%s) - t0 )) s"

# ---- fix-ups an extract-only tree needs ---------------------------------------------------------
lib=$tmp/usr/lib/$MULTIARCH

# 1. Absolute symlinks (e.g. /usr/lib/<triplet>/libfoo.so -> /lib/<triplet>/libfoo.so.1 in packages that
#    predate merged /usr) would point into the HOST when the tree is used as a sysroot: make them
#    relative to the link's own folder, resolved inside the tree.
n_abs=0
while IFS= read -r -d '' link; do
  target=$(readlink -- "$link")
  case "$target" in /*) ;; *) continue ;; esac
  rel=$(realpath -m --relative-to="$(dirname -- "$link")" -- "$tmp$target")
  ln -sfn -- "$rel" "$link"
  n_abs=$((n_abs + 1))
done < <(find "$tmp" -type l -print0)
say "made $n_abs absolute symlinks relative"

# 2. update-alternatives never ran, so sonames that Debian provides through alternatives are missing
#    (libblas.so.3 -> blas/libblas.so.3, liblapack.so.3 -> lapack/liblapack.so.3, which OpenCV's core
#    needs: undefined sgesdd_/cblas_cgemm at link time otherwise). Emulate them generically: walk the
#    DT_NEEDED closure of every shared library the project links (ROOTS) and, for a soname that is
#    not in the library path, link the provider found in a sub-folder of the library folder (that is
#    where alternatives-managed libraries live); its unversioned dev name (.so) follows the same way.
#    The walk doubles as a check that everything the project links resolves inside the tree.
ROOTS=(libopencv_core.so libopencv_imgproc.so libopencv_video.so libopencv_features2d.so
       libopencv_calib3d.so libopencv_imgcodecs.so libyaml-cpp.so libgpiod.so libhidapi-hidraw.so
       libhidapi-libusb.so libstdc++.so.6 libm.so.6 libc.so.6)
libdirs=("$tmp/usr/lib/$MULTIARCH" "$tmp/lib/$MULTIARCH" "$tmp/usr/lib" "$tmp/lib")
find_in_path() {   # find_in_path SONAME [EXTRA_DIR]: print the path the loader/linker would use
  local d
  for d in "${2:-}" "${libdirs[@]}"; do
    [ -n "$d" ] && [ -e "$d/$1" ] && { echo "$d/$1"; return 0; }
  done
  return 1
}
declare -A visited=()
queue=()
missing=()
linked=()
for so in "${ROOTS[@]}"; do
  p=$(find_in_path "$so") || { missing+=("$so (a library the project links)"); continue; }
  queue+=("$p")
done
while [ ${#queue[@]} -gt 0 ]; do
  f=$(realpath -- "${queue[0]}")
  queue=("${queue[@]:1}")
  [ -z "${visited[$f]:-}" ] || continue
  visited[$f]=1
  while IFS= read -r so; do
    if p=$(find_in_path "$so" "$(dirname -- "$f")"); then
      queue+=("$p")
      continue
    fi
    mapfile -t providers < <(find "$lib" -mindepth 2 -maxdepth 2 \( -type f -o -type l \) -name "$so" | sort)
    if [ ${#providers[@]} -eq 0 ]; then
      missing+=("$so (needed by ${f#"$tmp"})")
      continue
    fi
    # Several providers (e.g. reference BLAS and OpenBLAS): take the first in sort order, as Debian's
    # priorities pick exactly one too; all providers of a soname are ABI-compatible by contract.
    rel=${providers[0]#"$lib/"}
    ln -sfn -- "$rel" "$lib/$so"
    linked+=("$so -> $rel")
    dev=${so%%.so*}.so
    if [ ! -e "$lib/$dev" ] && [ -e "$lib/$(dirname -- "$rel")/$dev" ]; then
      ln -sfn -- "$(dirname -- "$rel")/$dev" "$lib/$dev"
      linked+=("$dev -> $(dirname -- "$rel")/$dev")
    fi
    queue+=("$lib/$so")
  done < <("$readelf" -d -- "$f" 2>/dev/null | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
done
say "checked the link closure: ${#visited[@]} shared libraries"
[ ${#linked[@]} -eq 0 ] || { say "alternatives links:"; printf '  %s\n' "${linked[@]}"; }
# A soname nobody provides means a dependency is missing from the tree: linking would fail later with
# a much less clear message, so stop here.
if [ ${#missing[@]} -gt 0 ]; then
  printf '  %s\n' "${missing[@]}" >&2
  die "the libraries above are needed but provided by nothing in the tree; left in $tmp"
fi

# 3. The extract hook above recorded which package versions went in (a board running our binaries
#    should have the same ones). Drop what is left for apt/dpkg (cache, lists): a sysroot needs neither.
[ -s "$tmp/.vio-sysroot.packages" ] || die "the package manifest was not written; left in $tmp"
rm -rf -- "$tmp/var/cache/apt/archives/"*.deb "$tmp/var/lib/apt/lists/"* 2>/dev/null || true

# ---- sanity check, stamp, swap ------------------------------------------------------------------
for f in usr/include/opencv4/opencv2/core.hpp usr/include/eigen3/Eigen/Core usr/include/gtest/gtest.h \
         usr/include/gmock/gmock.h usr/include/yaml-cpp/yaml.h usr/include/gpiod.h \
         usr/include/hidapi/hidapi.h lib/$MULTIARCH/libc.so.6 usr/lib/$MULTIARCH/libopencv_core.so \
         usr/lib/$MULTIARCH/libgtest.a lib/ld-linux-aarch64.so.1; do
  [ -e "$tmp/$f" ] || die "the new tree lacks $f (package list or archive broken?); left in $tmp"
done
{
  echo "hash=$want_hash"
  echo "suite=$suite"
  echo "fixup_revision=$FIXUP_REVISION"
  echo "packages=${PACKAGES[*]}"
  printf 'mirror=%s\n' "${mirrors[@]}"
  echo "created_utc=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
} >"$tmp/$STAMP_NAME"

if [ -n "${SUDO_UID:-}" ] && [ "${SUDO_UID}" != 0 ]; then
  chown -R -h "$SUDO_UID:${SUDO_GID:-$SUDO_UID}" -- "$tmp"
fi
rm -rf -- "$dir"
mv -- "$tmp" "$dir"
say "ready: $dir ($(du -sh -- "$dir" | cut -f1), $(( $(date +%s) - t0 )) s)"
