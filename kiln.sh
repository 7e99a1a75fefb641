#!/usr/bin/env bash
# kiln.sh: set up, build and run kiln on Debian 12.
#   ./kiln.sh demo [kiln demo flags]   install what is missing, build, run the demo
#   ./kiln.sh test                     install what is missing, build, run the test suite
#   ./kiln.sh deb                      build the Debian packages (kiln, kiln-solver) with CPack
#   ./kiln.sh deb-test                 build them, apt-get install them, build the example solvers
#                                      against /usr and check their images (changes /usr: for CI)
#   ./kiln.sh build | setup | bench | fuzz [SECONDS] | packages (print the Debian package list)
# Environment: KILN_BUILD_DIR (default build), KILN_LONG_TESTS=1 also runs tests labelled "long".
set -euo pipefail
cd "$(dirname "$0")"

BUILD_DIR=${KILN_BUILD_DIR:-build}
PACKAGES=(
  build-essential cmake ninja-build pkg-config ccache
  libfmt-dev zlib1g-dev libcli11-dev libopenimageio-dev
  libhdf5-dev libnetcdf-dev libopenmpi-dev openmpi-bin
  libavcodec-dev libavformat-dev libswscale-dev libavutil-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  liblz4-dev libzstd-dev libxxhash-dev nlohmann-json3-dev libtomlplusplus-dev gfortran
  clang libclang-rt-14-dev libomp-14-dev
  slurm-wlm munge  # the Slurm job-array test starts a one-node cluster on localhost
  libcpp-httplib-dev  # kiln explore serve
  libhwy-dev openimageio-tools  # the packet kernels; OpenImageIOConfig.cmake names the tools
  libspng-dev  # PNG rows streamed, and reading
  liblodepng-dev libdeflate-dev  # whole PNG images, compressed by libdeflate
  time  # bench/: the peak memory of whole kiln commands
  chromium chromium-driver python3  # the explorer's headless-browser test
)

say() { printf 'kiln.sh: %s\n' "$*" >&2; }

setup() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then say "all ${#PACKAGES[@]} Debian packages present"; return; fi
  say "installing ${#missing[@]} Debian packages: ${missing[*]}"
  local sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo)
  "${sudo[@]}" apt-get update -q
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
}

build() {
  if [ ! -f "$BUILD_DIR/build.ninja" ]; then
    cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release
  fi
  cmake --build "$BUILD_DIR"
}

# The dump reader under libFuzzer (clang, ASan, UBSan) for a fixed time,
# from a seed corpus of valid dumps.
fuzz() {
  local seconds=$1 dir="$BUILD_DIR-fuzz"
  say "fuzzing the dump reader for ${seconds} s (clang, ASan, UBSan) in $dir"
  CC=clang CXX=clang++ CFLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer" \
    CXXFLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" \
    LDFLAGS="-fsanitize=address,undefined" \
    cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DKILN_BUILD_FUZZERS=ON -DKILN_WITH_OIIO=OFF \
      -DKILN_WITH_MPI=OFF -DKILN_WITH_HDF5=OFF -DKILN_WITH_NETCDF=OFF -DKILN_WITH_FFMPEG=OFF -DKILN_WITH_EXPLORER=OFF -DKILN_BUILD_FORTRAN=OFF \
      >"$dir.log" 2>&1 &&
    cmake --build "$dir" --target dump_reader_fuzz dump_fuzz_seeds >>"$dir.log" 2>&1 || { cat "$dir.log"; exit 1; }
  rm -rf "$dir/corpus" && mkdir -p "$dir/corpus"
  "$dir/tests/fuzz/dump_fuzz_seeds" "$dir/corpus"
  "$dir/tests/fuzz/dump_reader_fuzz" -max_total_time="$seconds" -max_len=65536 -print_final_stats=1 \
    "$dir/corpus" 2>"$dir/fuzz.log" || { tail -60 "$dir/fuzz.log"; say "the fuzzer found a crash"; exit 1; }
  say "fuzzer: $(grep -E '^stat::number_of_executed_units' "$dir/fuzz.log" | awk '{print $2}') inputs, no crash"
}

cmd=${1:-demo}
[ "$cmd" = packages ] && { printf '%s\n' "${PACKAGES[@]}"; exit 0; }
[ $# -gt 0 ] && shift
case "$cmd" in
  setup) setup ;;
  build) setup; build ;;
  demo)
    setup; build
    "$BUILD_DIR/bin/kiln" demo --out kiln-demo "$@"
    ;;
  test)
    setup; build
    # Every file the build takes from the system comes from a package this
    # script installs (or one of their dependencies): what a fresh machine gets.
    python3 scripts/check_packages.py "$BUILD_DIR"
    labels=(-LE long)
    [ "${KILN_LONG_TESTS:-0}" = 1 ] && labels=()
    # The solver side alone must build without OpenImageIO, HDF5, netCDF, FFmpeg and MPI.
    say "solver-side build (KILN_WITH_OIIO/MPI/HDF5/NETCDF/FFMPEG=OFF) in $BUILD_DIR-solver"
    cmake -S . -B "$BUILD_DIR-solver" -G Ninja -DCMAKE_BUILD_TYPE=Release -DKILN_WITH_OIIO=OFF -DKILN_WITH_MPI=OFF \
      -DKILN_WITH_HDF5=OFF -DKILN_WITH_NETCDF=OFF -DKILN_WITH_FFMPEG=OFF -DKILN_WITH_EXPLORER=OFF >"$BUILD_DIR-solver.log" 2>&1 &&
      cmake --build "$BUILD_DIR-solver" >>"$BUILD_DIR-solver.log" 2>&1 || { cat "$BUILD_DIR-solver.log"; exit 1; }
    say "solver-side build OK"
    fuzz "${KILN_FUZZ_SECONDS:-30}"
    ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)" "${labels[@]}"
    ;;
  fuzz)
    setup
    fuzz "${1:-60}"
    ;;
  deb)
    setup; build
    (cd "$BUILD_DIR" && cpack -G DEB >/dev/null)
    say "packages: $(cd "$BUILD_DIR" && ls kiln_*.deb kiln-solver_*.deb | tr '\n' ' ')"
    ;;
  deb-test)
    setup; build
    (cd "$BUILD_DIR" && rm -f ./*.deb && cpack -G DEB >/dev/null)
    say "installing $(cd "$BUILD_DIR" && ls ./*.deb | tr '\n' ' ')with apt-get"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      "./$BUILD_DIR"/kiln_*.deb "./$BUILD_DIR"/kiln-solver_*.deb >/dev/null
    tests/integration/check_installed.sh "$PWD" /usr /usr/bin/kiln mpirun
    ;;
  bench)
    setup; build
    "$BUILD_DIR/bench/bench_pipeline" "$@"
    ;;
  *) say "unknown command '$cmd'; expected demo, test, build, setup, bench, fuzz, deb, deb-test or packages"; exit 2 ;;
esac
