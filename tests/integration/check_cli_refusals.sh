#!/usr/bin/env bash
# Arguments a command cannot act on are refused before any work: exit
# status 2 and a message that names the flag, the value and what was
# expected (never "internal error").
# Usage: check_cli_refusals.sh KILN
set -uo pipefail
kiln=$1
failed=0
refuse() {  # expected-substring args...
  local expected=$1
  shift
  local err status
  err=$(timeout 60 "$kiln" "$@" 2>&1 >/dev/null)  # a refusal is immediate; a regression must not hang
  status=$?
  if [ "$status" -ne 2 ] || [[ "$err" != *"$expected"* ]] || [[ "$err" == *"internal error"* ]]; then
    echo "kiln $*: exit $status, said: $err (expected exit 2 and '$expected')"
    failed=1
  fi
}
refuse "--finish-ranks 'abc': 'abc' is not a count" jobs plan --finish-ranks abc
refuse "'0' is not a count" jobs plan --finish-ranks 4,0
refuse "--ranks 64 --teams 0: expected" jobs plan --teams 0
refuse "--ranks -3 --teams 8: expected" jobs plan --ranks -3
refuse "--ranks 10 --teams 100: expected" jobs plan --ranks 10 --teams 100
refuse "--view '100x50x0': expected" jobs plan --view 100x50x0
# Numbers are the whole text and fit: sscanf and strtol stopped at junk and wrapped around.
refuse "--view '1024x512garbage': expected WxH[xLAYERS][*COUNT]" jobs plan --view 1024x512garbage
refuse "--view '1024x512*4294967297': expected WxH[xLAYERS][*COUNT]" jobs plan --view '1024x512*4294967297'
refuse "'4294967297' is not a count" jobs plan --finish-ranks 4294967297
refuse "--tiles '4294967297x1': expected WxH" finish /nonexistent/dumps --out /nonexistent/images --tiles 4294967297x1
refuse "--share '4294967297/4294967298': expected I/N" finish /nonexistent/dumps --out /nonexistent/images \
  --share 4294967297/4294967298
refuse "--share '1/2x': expected I/N" finish /nonexistent/dumps --out /nonexistent/images --share 1/2x
SLURM_ARRAY_TASK_ID=0 SLURM_ARRAY_TASK_STEP=-5 refuse "\$SLURM_ARRAY_TASK_STEP='-5': expected a step, a whole number from 1" \
  finish /nonexistent/dumps --out /nonexistent/images
refuse "--symmetric '1e999': expected auto or a number" render /nonexistent/solver.nc --var T --symmetric 1e999
# #SBATCH values: a newline would be a line of the script, a space the end of the option.
refuse "--partition \"batch\\nrm -rf /\": expected no whitespace" jobs slurm /nonexistent/dumps \
  --out /nonexistent/images --partition "$(printf 'batch\nrm -rf /')"
refuse "--time \"1:00 --qos=high\": expected no whitespace" jobs slurm /nonexistent/dumps --out /nonexistent/images \
  --time "1:00 --qos=high"
# Usage errors exit 2 as every other refusal does (CLI11's own codes were 105-109).
refuse "--no-such-flag" jobs plan --no-such-flag
refuse "DUMPDIR is required" finish
refuse "Could not convert: --threads = abc" render --threads abc
refuse "A is required" compare
refuse "--bricks '0x1x1': expected" demo --bricks 0x1x1 --out /nonexistent/never-written
refuse "--symmetric 'abc': expected auto or a number" render /nonexistent/solver.nc --var T --symmetric abc
refuse "--step-cells: applies to --scene only" render /nonexistent/solver.nc --var T --image /nonexistent/x.png --step-cells 2
if "$kiln" features 2>/dev/null | grep -Eq "^(HDF5|netCDF) +yes"; then  # the solver-file options exist
  refuse "--views: applies to solver files, not to --scene" render --scene builtin:reference --volume star \
    --views /nonexistent/views.toml --image /nonexistent/x.png
  refuse "--spacing '1,2,3junk': expected DX,DY,DZ" render /nonexistent/solver.nc --var T --image /nonexistent/x.png \
    --spacing 1,2,3junk
fi
if "$kiln" features 2>/dev/null | grep -Eq "^movies +yes"; then
  refuse "--fit '0x0': expected WxH with W, H >= 2" movie /nonexistent/images -o /nonexistent/m.webm --fit 0x0
  refuse "--fit '4294967298x1080': expected WxH with W, H >= 2" movie /nonexistent/images -o /nonexistent/m.webm \
    --fit 4294967298x1080
  refuse "--bitrate '5x': expected a rate > 0" movie /nonexistent/images -o /nonexistent/m.webm --bitrate 5x
  refuse "--background '2,0,0': expected R,G,B in 0..1" movie /nonexistent/images -o /nonexistent/m.webm --background 2,0,0
  refuse "--background '0,0,0.5x': expected R,G,B in 0..1" movie /nonexistent/images -o /nonexistent/m.webm --background 0,0,0.5x
  refuse "--background '0,0,0,1': expected R,G,B in 0..1" movie /nonexistent/images -o /nonexistent/m.webm --background 0,0,0,1
fi
# A folder with nothing to finish is said so, not counted as a failed item.
empty=$(mktemp -d)
err=$("$kiln" finish "$empty" --out "$empty/images" -q 2>&1 >/dev/null)
status=$?
if [ "$status" -ne 1 ] || [[ "$err" != *"$empty: no dump steps to finish"* ]] || [[ "$err" == *"items failed"* ]]; then
  echo "kiln finish of a folder without dumps: exit $status, said: $err"
  failed=1
fi
refuse "--poll -1: expected seconds between looks" finish "$empty" --out "$empty/images" --follow --poll -1
# kiln jobs slurm refuses at submission what every finish task would refuse:
# the finish's own format check, and a view the dumps written so far lack.
refuse "image format 'jpg' is unknown; expected one of png, ppm, exr" jobs slurm /nonexistent/dumps \
  --out /nonexistent/images --format png,jpg
if "$kiln" demo --out "$empty/demo" --grid 16 --image 32x32 --dumps 1 --bricks 1x1x1 --format ppm --no-movie \
  >/dev/null 2>&1; then
  refuse "--views 'star,nosuch': dump 0: no view 'nosuch'; it has star" jobs slurm "$empty/demo/dumps" \
    --out "$empty/images" --views star,nosuch
else
  echo "kiln demo did not write the dumps the --views check needs"
  failed=1
fi
# sbatch opens each task's log before the script runs: the log folder is made
# when the script is printed (to be piped into sbatch), not by the script.
if ! "$kiln" jobs slurm /nonexistent/dumps --out "$empty/printed" >/dev/null || [ ! -d "$empty/printed/logs" ]; then
  echo "kiln jobs slurm printed a script without making its log folder $empty/printed/logs"
  failed=1
fi
touch "$empty/afile"
refuse "log folder $empty/afile/logs: cannot be made or written (Not a directory); expected a folder" jobs slurm \
  /nonexistent/dumps --out "$empty/images" --log-folder "$empty/afile/logs" --script "$empty/job.sh"
[ -e "$empty/job.sh" ] && echo "kiln jobs slurm wrote $empty/job.sh though its log folder cannot be made" && failed=1
TMPDIR="$empty/missing" KILN_CACHE_DIR="$empty/cache" refuse \
  "\$TMPDIR $empty/missing: No such file or directory; expected a writable folder" jobs plan --measure
# --paper is a preset: --ranks and --teams given with it win, and are said to.
out=$(KILN_CACHE_DIR="$empty/cache" "$kiln" jobs plan --paper --ranks 1000 2>&1)
if [[ "$out" != *"--paper: the paper's run with --ranks 1000 (not 110592), as given"* ]] ||
  [[ "$out" != *"run: 1000 ranks in 216 teams"* ]]; then
  echo "kiln jobs plan --paper --ranks 1000 did not plan 1000 ranks and say so: $out"
  failed=1
fi
rm -rf "$empty"
[ "$failed" -eq 0 ] && echo "every refusal names its flag and value"
exit "$failed"
