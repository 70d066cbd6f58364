#!/usr/bin/env bash
# Output sets are put in place all together or not at all (tools/cli.c's
# cli_set_begin/cli_set_end): envbake's six faces, texmip's level files, an
# OBJ and its MTL, a main output and its side files. Failures injected at the
# k-th file (TK_TEST_FAULT: a write that fails, a rename into place that
# fails, SIGTERM mid-set) and a full disk (a file-size limit that only a
# later, larger member passes) must leave the old set whole and no temporary
# file; a run that succeeds replaces every member, keeping each one's mode.
# usage: sets.sh TOOLS_DIR DATA_DIR TMP
set -u
bin=$1 data=$2 tmp=$3/cli-sets.$$
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/lib.sh"

# old FILES...: each member holds "old NAME", mode 640
old() { for f in "$@"; do echo "old $f" > "$f"; chmod 640 "$f"; done; }
is_old() { printf 'old %s\n' "$1" | cmp -s - "$1"; }
# still_old LABEL FILES...: none was replaced (a missing one was never there)
still_old() {
  local label=$1; shift
  for f in "$@"; do is_old "$f" && ok || fail "$label: $f is not the old one"; done
}
no_tmp() {
  local left; left=$(find "$tmp" -name '.texkit.tmp-*' | head -3)
  [ -z "$left" ] && ok || { fail "$1: temporary files left: $left"; find "$tmp" -name '.texkit.tmp-*' -delete; }
}

# set LABEL "FILES" COMMAND...: the faults at the first and the last member
# (the last rename failing undoes every rename before it), then a good run
set_case() {
  local label=$1 files=$2; shift 2
  local n; n=$(echo $files | wc -w)
  for fault in hold:1 hold:$n rename:1 rename:$n signal:$n; do
    old $files
    TK_TEST_FAULT=$fault "$@" >"$tmp/out" 2>"$tmp/err" </dev/null
    local rc=$? want=1
    [ "${fault%%:*}" = signal ] && want=143
    [ $rc -eq $want ] && ok || fail "$label $fault: exit $rc, wanted $want ($(head -1 "$tmp/err"))"
    still_old "$label $fault" $files
    no_tmp "$label $fault"
    [ -z "$(find "$tmp" -name '*.old')" ] && ok || fail "$label $fault: a backup left: $(find "$tmp" -name '*.old')"
  done
  # a first run failing at its last member writes nothing at all
  rm -f $files
  TK_TEST_FAULT=hold:$n "$@" >/dev/null 2>&1 </dev/null
  for f in $files; do [ -e "$f" ] && fail "$label: $f written by a failed run" || ok; done
  # a good run replaces every member, each keeping its mode
  old $files
  "$@" >"$tmp/out" 2>"$tmp/err" </dev/null && ok || fail "$label: exit $? ($(head -1 "$tmp/err"))"
  for f in $files; do
    is_old "$f" && fail "$label: $f not replaced" || ok
    [ "$(stat -c %a "$f")" = 640 ] && ok || fail "$label: $f mode $(stat -c %a "$f"), not the replaced file's 640"
  done
  no_tmp "$label"
}

python3 - "$tmp/pano.png" "$tmp/noise.png" <<'PY'
import os, struct, sys, zlib
def png(path, w, h, row):
    raw = b"".join(b"\0" + row(y) for y in range(h))
    def chunk(k, b): return struct.pack(">I", len(b)) + k + b + struct.pack(">I", zlib.crc32(k + b))
    open(path, "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                          + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
png(sys.argv[1], 64, 32, lambda y: os.urandom(64 * 3))
png(sys.argv[2], 128, 128, lambda y: os.urandom(128 * 3))
PY

d=$tmp/env; mkdir -p "$d"
faces=""; for f in px nx py ny pz nz; do faces="$faces $d/f_$f.exr"; done
set_case "envbake faces" "$faces" "$bin/envbake" -q --to faces "$tmp/pano.png" -o "$d/f_%s.exr"
set_case "envbake + --sh" "$d/cube.exr $d/sh.json" "$bin/envbake" -q "$tmp/pano.png" -o "$d/cube.exr" --sh "$d/sh.json"

d=$tmp/mip; mkdir -p "$d"
levels=""; for k in 0 1 2 3 4 5 6 7; do levels="$levels $d/noise_$k.png"; done
set_case "texmip --separate" "$levels" "$bin/texmip" -q --separate --type png --out-dir "$d" "$tmp/noise.png"

d=$tmp/bump; mkdir -p "$d"
set_case "texbump + --preview" "$d/n.png $d/p.png" "$bin/texbump" -q "$tmp/noise.png" -o "$d/n.png" --preview "$d/p.png"

d=$tmp/uv; mkdir -p "$d"
set_case "texuv obj + mtl" "$d/cube.obj $d/cube.mtl" "$bin/texuv" -q "$data/cube.obj" -o "$d/cube.obj"
set_case "texconv obj + mtl" "$d/c.obj $d/c.mtl" "$bin/texconv" -q "$data/cube.obj" -o "$d/c.obj"

# a full disk at the set's second, larger member: envbake writes the cube
# (~19 KiB) and then its --preview (~100 KiB of noise), which a 32 KiB
# file-size limit stops: neither is replaced
d=$tmp/full; mkdir -p "$d"
old "$d/cube.exr" "$d/preview.png"
bash -c 'ulimit -f 64; exec "$@"' full "$bin/envbake" -q "$tmp/pano.png" -o "$d/cube.exr" --preview "$d/preview.png" \
  >"$tmp/out" 2>"$tmp/err" </dev/null
rc=$?
[ $rc -eq 1 ] && ok || fail "full disk: exit $rc, wanted 1"
has "$(cat "$tmp/err")" "$d/preview.png"
still_old "full disk" "$d/cube.exr" "$d/preview.png"
no_tmp "full disk"
# (the cube alone fits under the limit: the preview is what failed)
bash -c 'ulimit -f 64; exec "$@"' full "$bin/envbake" -q "$tmp/pano.png" -o "$d/cube.exr" && ! is_old "$d/cube.exr" &&
  ok || fail "envbake: the cube alone not written under the limit"

finish "output sets"
