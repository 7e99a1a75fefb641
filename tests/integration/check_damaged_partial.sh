#!/usr/bin/env bash
# The finding that started the reliability work, as a user meets it: flip
# the sign of x1 in one partial record of a demo dump. `kiln dump verify`
# reports it (named, also when given the whole folder), and `kiln finish` must too: exit status 1, the file, dump and
# view named, that view's image not written, the other view's image written.
# Usage: check_damaged_partial.sh KILN
set -euo pipefail
kiln=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$kiln" demo --out "$work/demo" --no-movie --dumps 1 --grid 32 --image 96x72 --bricks 2x2x1 --format png >/dev/null 2>&1
file=$work/demo/dumps/dump.000000/rank.000001.kiln
python3 - "$file" <<'PY'
import struct, sys
path = sys.argv[1]
data = bytearray(open(path, "rb").read())
index_offset, index_length = struct.unpack_from("<QQ", data, len(data) - 40)
count = struct.unpack_from("<I", data, index_offset + 16)[0]
for i in range(count):
    kind, view, brick, layer, offset, length = struct.unpack_from("<IIIIQQ", data, index_offset + 24 + 32 * i)
    if kind == 2 and view == 0:
        x1 = offset + 16 + 16 + 48 + 8  # record header, ids, brick box, x0 and y0
        struct.pack_into("<i", data, x1, -struct.unpack_from("<i", data, x1)[0])
        break
open(path, "wb").write(data)
PY
if "$kiln" dump verify "$file" >/dev/null; then echo "dump verify took the damaged file"; exit 1; fi
# The folder stands for every dump file in it: the damaged one named BAD, the others ok.
if "$kiln" dump verify "$work/demo/dumps" > "$work/verify"; then echo "dump verify took the folder"; exit 1; fi
grep -q "^BAD $file: " "$work/verify" && grep -q "^3 of 4 dump files verified" "$work/verify" ||
  { echo "dump verify of the folder:"; cat "$work/verify"; exit 1; }
mkdir "$work/none"
if "$kiln" dump verify "$work/none" 2> "$work/err"; then echo "dump verify took a folder without dumps"; exit 1; fi
grep -q "no dump files" "$work/err" || { echo "a folder without dumps:"; cat "$work/err"; exit 1; }
set +e
"$kiln" finish "$work/demo/dumps" --out "$work/images" -q > "$work/out" 2> "$work/err"
status=$?
set -e
[ "$status" -eq 1 ] || { echo "kiln finish exited $status with a damaged partial"; cat "$work/out" "$work/err"; exit 1; }
grep -q "rank.000001.kiln" "$work/err" && grep -q "dump 0 view 0 'star'" "$work/err" ||
  { echo "the failure does not name the file, dump and view:"; cat "$work/err"; exit 1; }
[ ! -e "$work/images/star.000000.png" ] || { echo "the damaged view's image was written"; exit 1; }
[ -e "$work/images/star-top.000000.png" ] || { echo "the other view was not finished"; exit 1; }
echo "a damaged partial fails its item, named; the rest is finished"
