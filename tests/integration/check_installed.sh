#!/usr/bin/env bash
# kiln as a solver finds it: installed (a prefix from `cmake --install`, or
# /usr from the Debian packages), the example solvers are built outside the
# source tree by their own CMake projects and by the Fortran Makefile with
# pkg-config, run under mpirun, finished by the installed kiln tool, and
# their images compared with `kiln demo`'s one-brick images (1/255).
#   check_installed.sh SOURCE_DIR PREFIX KILN MPIEXEC
# PREFIX "/usr": the packages are installed; otherwise a plain prefix.
set -euo pipefail
src=$1 prefix=$2 kiln=$3 mpiexec=$4
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
say() { printf 'check_installed: %s\n' "$*"; }

cmake_args=(-G Ninja -DCMAKE_BUILD_TYPE=Release)
if [ "$prefix" != /usr ]; then
  cmake_args+=("-DCMAKE_PREFIX_PATH=$prefix")
  export PKG_CONFIG_PATH="$prefix/lib/pkgconfig${PKG_CONFIG_PATH:+:$PKG_CONFIG_PATH}"
fi
# Nothing of the source or build tree may leak in: copy the examples out.
cp -r "$src/examples/c_solver" "$src/examples/fortran_solver" "$work/"

say "C solver: CMake find_package(kiln COMPONENTS mpi)"
cmake -S "$work/c_solver" -B "$work/build-c" "${cmake_args[@]}" >"$work/c.log" 2>&1 &&
  cmake --build "$work/build-c" >>"$work/c.log" 2>&1 || { cat "$work/c.log"; exit 1; }
say "Fortran solver: CMake find_package(kiln COMPONENTS mpi fortran)"
cmake -S "$work/fortran_solver" -B "$work/build-f" "${cmake_args[@]}" >"$work/f.log" 2>&1 &&
  cmake --build "$work/build-f" >>"$work/f.log" 2>&1 || { cat "$work/f.log"; exit 1; }
say "Fortran solver: Makefile with pkg-config ($(pkg-config --libs kiln-fortran))"
make -C "$work/fortran_solver" >"$work/m.log" 2>&1 || { cat "$work/m.log"; exit 1; }

# Only the installed libraries: every kiln library the programs load is under the prefix.
for program in "$work/build-c/c_solver" "$work/build-f/fortran_solver" "$work/fortran_solver/fortran_solver"; do
  libs=$(ldd "$program" | awk '/libkiln/ {print $3}')
  [ -n "$libs" ] || { say "$program loads no libkiln"; exit 1; }
  for lib in $libs; do
    case "$(readlink -f "$lib")" in "$(readlink -f "$prefix")"/*) ;; *) say "$program loads $lib, outside $prefix"; exit 1 ;; esac
  done
done

args=(--grid 32 --image 96x80 --dumps 2)
"$kiln" demo --out "$work/demo" --bricks 1x1x1 --format png "${args[@]}" >/dev/null 2>&1
"$mpiexec" -np 2 "$work/build-c/c_solver" "$work/c2" "${args[@]}"
"$mpiexec" -np 4 "$work/build-c/c_solver" "$work/c4" "${args[@]}" --team 2
"$mpiexec" -np 2 "$work/build-f/fortran_solver" "$work/f2" 32 96 80 2 1
"$mpiexec" -np 4 "$work/fortran_solver/fortran_solver" "$work/m4" 32 96 80 2 3
files=$(ls "$work/c4/dump.000000" | wc -l)
[ "$files" -eq 2 ] || { say "c4: expected 2 team files per dump, found $files"; exit 1; }
for run in c2 c4 f2 m4; do
  [ -f "$work/$run/run.end" ] || { say "$run: no run.end marker"; exit 1; }
  "$kiln" finish "$work/$run" --out "$work/$run-images" >/dev/null 2>&1
  for image in "$work"/demo/images/*.png; do
    "$kiln" compare "$image" "$work/$run-images/$(basename "$image")" --tolerance 0.0039216
  done
done
say "installed kiln: C (CMake), Fortran (CMake, Makefile + pkg-config) solvers match the demo: c2 c4 f2 m4"

# The heavy libraries are modules installed beside the programs: an EXR and
# a movie load kiln-image-oiio.so and kiln-movie-ffmpeg.so from the prefix.
LD_DEBUG=files "$kiln" finish "$work/c2" --out "$work/c2-exr" --format exr --movie "$work/c2.webm" --view star \
  >"$work/modules.log" 2>&1 || { tail -20 "$work/modules.log"; exit 1; }
for module in kiln-image-oiio.so kiln-movie-ffmpeg.so; do
  grep -q "file=$(readlink -f "$prefix")/libexec/kiln/$module \|file=$prefix/libexec/kiln/$module " "$work/modules.log" ||
    { say "$module was not loaded from $prefix/libexec/kiln"; grep "kiln-.*\.so" "$work/modules.log" | head -5; exit 1; }
done
[ -s "$work/c2.webm" ] && ls "$work/c2-exr"/star.*.exr >/dev/null || { say "no movie or EXR images"; exit 1; }
say "installed kiln: the OpenImageIO and FFmpeg modules load from $prefix/libexec/kiln"
