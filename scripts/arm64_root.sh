#!/usr/bin/env bash
# Unpacks the arm64 (AArch64) -dev packages this package builds against into a folder, for the cross build
# (cmake/aarch64-linux-gnu.cmake): Debian's own .deb files, resolved and downloaded by apt with a private state
# (an empty dpkg status, arm64 only, under ROOT/apt), so the host's apt and dpkg are not touched
# (no `dpkg --add-architecture`), then `dpkg -x` into ROOT. libopencv-dev is not Multi-Arch: same and cannot be
# co-installed with the amd64 one; unpacked in a folder it need not be. The C library and libstdc++ come from
# the cross toolchain (crossbuild-essential-arm64) and are not unpacked, so headers and the dynamic loader
# are never mixed. Usage: arm64_root.sh ROOT [extra packages...]; ROOT/.complete marks a finished tree.
set -eo pipefail
[ -d /usr/aarch64-linux-gnu/lib ] || { echo "!! arm64_root.sh: no cross toolchain: apt-get install crossbuild-essential-arm64" >&2; exit 1; }
ROOT="${1:?usage: arm64_root.sh ROOT [packages...]}"
shift
MIRROR="${SGP_DEBIAN_MIRROR:-http://deb.debian.org/debian}"
SECURITY="${SGP_DEBIAN_SECURITY:-http://deb.debian.org/debian-security}"
KEYRING=/usr/share/keyrings/debian-archive-keyring.gpg
PACKAGES=(libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libopencv-calib3d-dev libyaml-cpp-dev
  libeigen3-dev nlohmann-json3-dev libcli11-dev libgtest-dev libbenchmark-dev libxrt-dev uuid-dev "$@")
ALONE=(libopencv-dev)
# What the cross toolchain already has for arm64 (its own copies under /usr/aarch64-linux-gnu).
TOOLCHAIN_OWN='^(libc6|libc6-dev|libc-dev-bin|linux-libc-dev|libgcc-s1|libgcc-12-dev|libstdc\+\+6|libstdc\+\+-12-dev|libasan8|libatomic1|libgomp1|libhwasan0|libitm1|liblsan0|libtsan2|libubsan1|gcc-12-base)_'

if [ -f "$ROOT/.complete" ] && [ "$(cat "$ROOT/.complete")" = "${PACKAGES[*]} ${ALONE[*]}" ]; then
  echo ">> arm64 packages already unpacked in $ROOT" >&2
  exit 0
fi
apt_dir="$ROOT/apt"
mkdir -p "$apt_dir/lists/partial" "$apt_dir/archives/partial" "$apt_dir/etc/preferences.d" "$apt_dir/etc/apt.conf.d"
: >"$apt_dir/status"
cat >"$apt_dir/sources.list" <<SOURCES
deb [arch=arm64 signed-by=$KEYRING] $MIRROR bookworm main
deb [arch=arm64 signed-by=$KEYRING] $MIRROR bookworm-updates main
deb [arch=arm64 signed-by=$KEYRING] $SECURITY bookworm-security main
SOURCES
APT=(apt-get -q -o "APT::Architecture=arm64" -o "APT::Architectures::=arm64" -o "Dir::State=$apt_dir"
  -o "Dir::State::Lists=$apt_dir/lists" -o "Dir::State::status=$apt_dir/status" -o "Dir::Cache=$apt_dir"
  -o "Dir::Cache::Archives=$apt_dir/archives" -o "Dir::Etc::SourceList=$apt_dir/sources.list"
  -o "Dir::Etc::SourceParts=$apt_dir/etc/none" -o "Dir::Etc::Parts=$apt_dir/etc/apt.conf.d"
  -o "Dir::Etc::PreferencesParts=$apt_dir/etc/preferences.d" -o "Debug::NoLocking=1"
  -o "APT::Sandbox::User=root" -o "Acquire::Languages=none")
echo ">> arm64 package lists ($MIRROR)" >&2
"${APT[@]}" update >"$ROOT/apt.log" 2>&1 || { tail -n 20 "$ROOT/apt.log" >&2; echo "!! apt-get update (arm64) failed" >&2; exit 1; }
echo ">> downloading the arm64 packages and what they depend on: ${PACKAGES[*]}" >&2
"${APT[@]}" install -y --download-only --no-install-recommends "${PACKAGES[@]}" >>"$ROOT/apt.log" 2>&1 ||
  { tail -n 20 "$ROOT/apt.log" >&2; echo "!! downloading the arm64 packages failed" >&2; exit 1; }
# OpenCV's CMake configuration is in libopencv-dev, which depends on every module's -dev package (contrib, dnn,
# video...): that one alone, without what it depends on.
(cd "$apt_dir/archives" && "${APT[@]}" download "${ALONE[@]}" >>"$ROOT/apt.log" 2>&1) ||
  { tail -n 20 "$ROOT/apt.log" >&2; echo "!! downloading ${ALONE[*]} (arm64) failed" >&2; exit 1; }
n=0
for deb in "$apt_dir"/archives/*.deb; do
  if basename "$deb" | grep -qE "$TOOLCHAIN_OWN"; then
    continue
  fi
  dpkg-deb -x "$deb" "$ROOT"
  n=$((n + 1))
done
# Absolute links point into the host: make them point into ROOT.
while IFS= read -r link; do
  target="$(readlink "$link")"
  case "$target" in /usr/aarch64-linux-gnu/*) ;; /*) ln -sfn "$ROOT$target" "$link" ;; esac
done < <(find "$ROOT/usr" "$ROOT/lib" -type l 2>/dev/null)
# The toolchain's C library, libstdc++ and loader appear in the root too (links), so `qemu-aarch64 -L ROOT` finds
# every library where an arm64 system has it, including those in /usr/lib and in RUNPATH folders.
mkdir -p "$ROOT/lib/aarch64-linux-gnu"
for f in /usr/aarch64-linux-gnu/lib/*.so*; do
  to="$ROOT/lib/aarch64-linux-gnu/$(basename "$f")"
  [ -e "$to" ] && [ ! -L "$to" ] || ln -sfn "$f" "$to"
done
ln -sfn /usr/aarch64-linux-gnu/lib/ld-linux-aarch64.so.1 "$ROOT/lib/ld-linux-aarch64.so.1"
# The BLAS and LAPACK that OpenCV links are chosen by update-alternatives when installed; here: the reference ones.
lib="$ROOT/usr/lib/aarch64-linux-gnu"
for alt in blas/libblas.so.3 lapack/liblapack.so.3; do
  [ -e "$lib/$alt" ] && [ ! -e "$lib/$(basename "$alt")" ] && ln -s "$alt" "$lib/$(basename "$alt")"
done
# Its module list names every module's library and stops at the first one not unpacked: those that are missing
# (modules this package does not link) are left out of the check instead.
sed -i -E 's/if\(NOT EXISTS "\$\{(_cmake_file|file)\}" ?\)/if(FALSE)  # arm64_root.sh: modules not unpacked are not checked/' \
  "$lib/cmake/opencv4/OpenCVModules.cmake"
echo "${PACKAGES[*]} ${ALONE[*]}" >"$ROOT/.complete"
echo ">> unpacked $n arm64 packages into $ROOT ($(du -sh "$apt_dir/archives" | cut -f1) of .deb files)" >&2
