#!/usr/bin/env bash
# The heavy libraries load only for the commands that use them: OpenImageIO
# and FFmpeg are modules no program links (kiln-image-oiio.so,
# kiln-movie-ffmpeg.so, loaded on first use), and the commands a loop or a
# Slurm array runs thousands of times link no MPI, HDF5 or netCDF either.
#   check_light_commands.sh BIN_DIR [MODULE...]   (the modules this build makes)
set -euo pipefail
bin=$1
shift
fail=0
check() {  # PROGRAM PATTERN WHAT
  local libraries found
  libraries=$(ldd "$bin/$1")  # fails the check when ldd does, not only when a pattern is found
  found=$(grep -oE "$2" <<<"$libraries" | sort -u | tr '\n' ' ' || true)
  if [ -n "$found" ]; then
    printf 'check_light_commands: %s links %s(expected no %s)\n' "$1" "$found" "$3"
    fail=1
  fi
}
for program in kiln kiln-dump kiln-compare kiln-jobs kiln-finish kiln-demo kiln-movie kiln-render kiln-explore; do
  [ -x "$bin/$program" ] || continue
  check "$program" 'lib(OpenImageIO|avcodec|avformat|swscale)[^ ]*' "OpenImageIO or FFmpeg"
done
for program in kiln kiln-dump kiln-compare kiln-jobs; do
  [ -x "$bin/$program" ] || { printf 'check_light_commands: no %s in %s\n' "$program" "$bin"; fail=1; continue; }
  check "$program" 'lib(mpi|hdf5|netcdf)[^ ]*' "MPI, HDF5 or netCDF"
done
for module in "$@"; do
  [ "$(dirname "$module")" = "$bin" ] && [ -f "$module" ] ||
    { printf 'check_light_commands: %s is not a file beside the programs in %s\n' "$module" "$bin"; fail=1; }
done
[ "$fail" -eq 0 ] && printf 'check_light_commands: light commands link no heavy library; the modules are in %s\n' "$bin"
exit "$fail"
