#!/usr/bin/env bash
# `cmake --install` and the .deb: the installed binary runs from another
# folder, finds the installed scenarios, and the package declares its Debian
# dependencies. Usage: install_test.sh BUILD_DIR
set -euo pipefail
build="$1"
tmp="$(mktemp -d "${TEST_TMPDIR:-/tmp}/lvicalib_install.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT

cmake --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log"
bin="$tmp/prefix/bin/lvicalib"
test -x "$bin" || { echo "no installed binary at $bin"; exit 1; }
for f in share/lvicalib/configs/rig.example.yaml share/lvicalib/configs/sim/paper_suite.yaml \
         share/doc/lvicalib/README.md share/doc/lvicalib/LICENSE; do
  test -f "$tmp/prefix/$f" || { echo "not installed: $f"; exit 1; }
done
"$bin" --help > /dev/null

# A relative --scenario is found in the installed configs from any folder.
mkdir -p "$tmp/elsewhere"
(cd "$tmp/elsewhere" && "$bin" simulate --scenario configs/sim/short_test.yaml --duration 2 --out sim --quiet \
   > sim.log 2>&1) || { cat "$tmp/elsewhere/sim.log"; exit 1; }
test -s "$tmp/elsewhere/sim/data.bag" || { echo "simulate from the installed configs wrote no bag"; exit 1; }

# The .deb, with Depends computed from the binary's shared libraries.
(cd "$tmp" && cpack -G DEB --config "$build/CPackConfig.cmake" -B "$tmp/pkg" > "$tmp/cpack.log" 2>&1) ||
  { cat "$tmp/cpack.log"; exit 1; }
deb="$(ls "$tmp"/pkg/*.deb)"
depends="$(dpkg-deb -f "$deb" Depends)"
# (Ceres is linked statically from Debian's libceres-dev: its SuiteSparse libraries stand for it.)
# libcairo2 draws the report, in DejaVu Sans (fonts-dejavu-core, declared by hand in CMakeLists.txt);
# libapriltag3 detects the AprilGrid.
for lib in libcholmod libgoogle-glog libopencv-core libpcl-common librosbag-storage libyaml-cpp libcairo2 libapriltag3 fonts-dejavu-core; do
  grep -q "$lib" <<< "$depends" || { echo "$deb: Depends lacks $lib: $depends"; exit 1; }
done
dpkg-deb -c "$deb" > "$tmp/contents.txt"
grep -q "./usr/bin/lvicalib$" "$tmp/contents.txt" || { echo "$deb holds no usr/bin/lvicalib"; exit 1; }
grep -q "./usr/share/lvicalib/configs/sim/paper_suite.yaml$" "$tmp/contents.txt" ||
  { echo "$deb holds no configs"; exit 1; }
echo "installed and packaged: $(basename "$deb"), $(du -k "$deb" | cut -f1) kB; Depends: $depends"
