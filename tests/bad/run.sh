#!/usr/bin/env bash
# The bad-input harness: every tool of the table below, over every bad input
# (made by make_inputs.py into the build's tmp folder), over overwrite
# attempts, and under faults (signals mid-write, a file-size limit).
# usage: run.sh TOOLS_DIR DATA_DIR TMP
#
# Valid but odd inputs (NaN EXRs) must be done, with warnings naming them.
# For every run it asserts: the exit code (1; 2 for usage), a first stderr
# line "tool: FILE: what went wrong", no output and no temporary file left,
# the input's bytes unchanged, no sanitizer report, and an end within
# $limit seconds.
set -u
bin=$(cd "$1" && pwd) data=$(cd "$2" && pwd) tmp=$(cd "$3" && pwd)/bad.$$ here=$(cd "$(dirname "$0")" && pwd)
limit=${TK_BAD_LIMIT:-60}
rm -rf "$tmp"; mkdir -p "$tmp"
. "$here/../cli/lib.sh"

# THE TABLE: one line per tool (each new tool adds its line): its name, the
# output type of its runs, whether it takes -u, what it does with a valid
# image of NaN and infinite values (done: with warnings naming it; refused:
# exit 1 naming it), what --out-dir adds to an input's name (- nothing), the
# kind of good input it takes (image, pano: a lat-long panorama, mesh), the
# options every run of it needs (commas for spaces; - none), an output type
# it writes slowly enough to be caught mid-write (for the signal tests; -
# none), the output types tried under a file-size limit (- none).
#   tool     output  -u   NaN      suffix   kind   options        signals  file-size limit
tools="
texconv    png     no   done     -        image  -              tif      png jpg tif exr
texmip     tx      yes  done     -        image  -              tx       tx exr dds
texbump    png     no   refused  _normal  image  -              -        png exr
envbake    exr     no   refused  _latlong pano   -              -        -
texuv      obj     no   refused  _uv      mesh   -              -        -
texpreview png     no   refused  -        mesh   --size,32x32   -        -
"

# ---- helpers -----------------------------------------------------------------
sum() { cksum < "$1"; }
# no temporary file anywhere under a folder
no_tmp() {
  local left; left=$(find "$1" -name '.texkit.tmp-*' 2>/dev/null | head -3)
  [ -z "$left" ] && ok || fail "$2: temporary files left: $left"
}
sanitizer_quiet() {
  grep -qE "AddressSanitizer|LeakSanitizer|runtime error:" "$tmp/err" && fail "$1: sanitizer report: $(grep -m1 -E 'Sanitizer|runtime error' "$tmp/err")" || ok
}
# run WANT NAME_ON_LINE_1 LABEL -- command...: the exit code, the first line,
# the time bound, the sanitizers
run() {
  local want=$1 file=$2 label=$3; shift 4
  timeout -k 5 "$limit" "$@" >"$tmp/out" 2>"$tmp/err" </dev/null
  local got=$?
  local first; first=$(head -n 1 "$tmp/err")
  if [ "$got" -eq 124 ] || [ "$got" -eq 137 ]; then fail "$label: still running after ${limit}s"; return; fi
  [ "$got" -eq "$want" ] && ok || fail "$label: exit $got, wanted $want (stderr: $first)"
  if [ -n "$file" ]; then
    case "$first" in "$tool: $file: "*) ok ;; *) fail "$label: first stderr line is '$first', not '$tool: $file: ...'" ;; esac
  fi
  sanitizer_quiet "$label"
}

# ---- the inputs ----------------------------------------------------------------
good=$tmp/good; mkdir -p "$good"
cp "$data/checker.png" "$good/good.png"
"$bin/texconv" -q "$data/checker.png" -o "$good/good.jpg" &&
"$bin/texconv" -q "$data/cutout.png" -o "$good/good.exr" &&
"$bin/texmip" -q "$data/checker.png" -o "$good/good.dds" || { echo "cannot make the good inputs"; exit 1; }
bad=$tmp/in
odd=$tmp/odd
python3 "$here/make_inputs.py" "$bad" "$good/good.png" "$good/good.jpg" "$good/good.exr" "$good/good.dds" "$odd" || exit 1
mkdir "$bad/folder.png"
mkfifo "$bad/fifo.png"
if [ "$(id -u)" -ne 0 ]; then : > "$bad/unreadable.png"; chmod 000 "$bad/unreadable.png"; fi
inputs=$(find "$bad" -mindepth 1 -maxdepth 1 | sort)
inputs="$inputs /dev/zero /dev/urandom $bad/missing.png"
# a noise image large enough that writing it takes a while (fault tests)
python3 - "$tmp/noise.png" <<'PY'
import os, struct, sys, zlib
w = h = 1536
rows = b"".join(b"\0" + os.urandom(3 * w) for _ in range(h))
def chunk(k, b): return struct.pack(">I", len(b)) + k + b + struct.pack(">I", zlib.crc32(k + b))
open(sys.argv[1], "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    + chunk(b"IDAT", zlib.compress(rows, 0)) + chunk(b"IEND", b""))
PY

while read -r tool ext has_u nan suffix kind args slow limited; do
  [ -z "$tool" ] && continue
  [ "$suffix" = - ] && suffix=
  [ "$limited" = - ] && limited=
  # the options every run needs, through a wrapper that execs the tool (its
  # name in its messages and its process id stay the tool's)
  T=$bin/$tool
  if [ "$args" != - ]; then
    T=$tmp/run-$tool
    printf '#!/bin/sh\nexec "%s" %s "$@"\n' "$bin/$tool" "${args//,/ }" > "$T"; chmod +x "$T"
  fi
  case $kind in image) good_in=$data/checker.png ;; pano) good_in=$data/sky.exr ;; mesh) good_in=$data/cube.obj ;; esac
  # ---- every bad input: exit 1, the input named, nothing written -------------
  for in in $inputs; do
    o=$tmp/w/$tool/out.$ext
    rm -rf "$tmp/w/$tool"; mkdir -p "$tmp/w/$tool"
    before=; [ -f "$in" ] && [ -r "$in" ] && before=$(sum "$in")
    run 1 "$in" "$tool $in" -- "$T" "$in" -o "$o"
    [ -e "$o" ] && fail "$tool $in: output written" || ok
    no_tmp "$tmp/w/$tool" "$tool $in"
    if [ -n "$before" ]; then [ "$(sum "$in")" = "$before" ] && ok || fail "$tool $in: input changed"; fi
  done
  # valid but odd inputs (NaN and infinite values): done, every warning naming the file
  for in in "$odd"/*; do
    if [ "$nan" = refused ]; then
      run 1 "$in" "$tool $in" -- "$T" "$in" -o "$tmp/w/$tool/odd.$ext"
      [ -e "$tmp/w/$tool/odd.$ext" ] && fail "$tool $in: output written" || ok
      continue
    fi
    run 0 "" "$tool $in" -- "$T" -q "$in" -o "$tmp/w/$tool/odd.$ext"
    "$T" "$in" -o "$tmp/w/$tool/odd.$ext" 2>"$tmp/err" >/dev/null
    bad_lines=$(grep -v "^$tool: warning: $in: " "$tmp/err")
    [ -z "$bad_lines" ] && ok || fail "$tool $in: a line not naming the file: $bad_lines"
  done
  # --lenient reads a truncated JPEG with a warning naming it (tools of images of any shape)
  if [ "$kind" = image ]; then
    run 0 "" "$tool --lenient" -- "$T" --lenient "$bad/cut_50pct.jpg" -o "$tmp/w/$tool/lenient.$ext"
    grep -q "^$tool: warning: $bad/cut_50pct.jpg: " "$tmp/err" && ok || fail "$tool --lenient: no warning: $(cat "$tmp/err")"
  fi
  # --max-pixels below a good image's size refuses it, naming it
  if [ "$kind" != mesh ]; then
    run 1 "$good/good.png" "$tool --max-pixels" -- "$T" --max-pixels 1000 "$good/good.png" -o "$tmp/w/$tool/mp.$ext"
    grep -q "over the limit of 1000 pixels" "$tmp/err" && ok || fail "$tool --max-pixels: $(cat "$tmp/err")"
  fi
  run 2 "" "$tool --max-pixels x" -- "$T" --max-pixels x "$good/good.png" -o "$tmp/w/$tool/mp.$ext"
  # an empty output name is a usage error (exit 2), said as one
  run 2 "" "$tool -o ''" -- "$T" "$good_in" -o ''
  grep -q -- "-o wants a name" "$tmp/err" && ok || fail "$tool -o '': $(head -n 1 "$tmp/err")"
  run 2 "" "$tool --out-dir ''" -- "$T" "$good_in" --out-dir ''
  # a bad value names the option as typed (texbump's --strength is --height-range's alias)
  if [ "$tool" = texbump ]; then
    for o in --strength --strength=; do
      if [ "$o" = --strength ]; then run 2 "" "$tool $o abc" -- "$T" "$good_in" -o "$tmp/x.png" --strength abc
      else run 2 "" "$tool ${o}abc" -- "$T" "$good_in" -o "$tmp/x.png" --strength=abc; fi
      grep -q -- "--strength" "$tmp/err" && ! grep -q -- "--height-range" "$tmp/err" && ok || fail "$tool $o abc: $(head -n 1 "$tmp/err")"
    done
  fi
  # getopt's messages name the tool, not its path
  run 2 "" "$tool --bogus" -- "$T" --bogus
  case "$(head -n 1 "$tmp/err")" in "$tool: "*) ok ;; *) fail "$tool --bogus: $(head -n 1 "$tmp/err")" ;; esac

  # ---- overwrites: the same file under other names -----------------------------
  w=$tmp/ow/$tool; mkdir -p "$w"
  "$T" -q "$good_in" -o "$w/in.$ext" || fail "$tool: cannot make its own output"
  ln -s in.$ext "$w/link.$ext"; ln "$w/in.$ext" "$w/hard.$ext"; ln -s "$w" "$tmp/ow/$tool-folder"
  keep=$(sum "$w/in.$ext")
  # what the runs below that must succeed read: the output itself, or (a tool
  # whose outputs are not of its kind: texpreview's images of meshes) a good input
  src=$w/in.$ext iext=$ext
  if [ "$kind" = mesh ] && [ "$ext" != obj ]; then
    iext=obj src=$w/src.obj; cp "$good_in" "$src"; cp "$data/cube.mtl" "$data/checker.png" "$w/"
  fi
  for o in in.$ext ./in.$ext link.$ext hard.$ext "$tmp/ow/$tool-folder/in.$ext" "$w/../$tool/in.$ext"; do
    cd "$w"; run 1 "$o" "$tool in.$ext -o $o" -- "$T" in.$ext -o "$o"; cd - > /dev/null
    grep -q "would overwrite the input" "$tmp/err" && ok || fail "$tool -o $o: $(cat "$tmp/err")"
    [ "$(sum "$w/in.$ext")" = "$keep" ] && ok || fail "$tool -o $o: the input changed"
  done
  if [ -z "$suffix" ]; then
    run 1 "$w/in.$ext" "$tool --out-dir over its input" -- "$T" --out-dir "$w" "$w/in.$ext"
  else # its outputs are named apart from its inputs
    run 0 "" "$tool --out-dir beside its input" -- "$T" -q --out-dir "$w" "$w/in.$ext"
    rm -f "$w/in$suffix.$ext"
  fi
  [ "$(sum "$w/in.$ext")" = "$keep" ] && ok || fail "$tool --out-dir: the input changed"
  # a case variant: the same file where the file system folds case, another where not
  : > "$w/probe"; if [ -e "$w/PROBE" ]; then folds=1; else folds=0; fi
  if [ $folds = 1 ]; then run 1 "IN.$ext" "$tool -o IN.$ext" -- "$T" "$w/in.$ext" -o "$w/IN.$ext"
  else run 0 "" "$tool -o IN.$ext" -- "$T" -q "$src" -o "$w/IN.$ext"; [ -s "$w/IN.$ext" ] && ok || fail "$tool: IN.$ext not written"; fi
  [ "$(sum "$w/in.$ext")" = "$keep" ] && ok || fail "$tool -o IN.$ext: the input changed"
  # two inputs of one batch with one output: refused, nothing written
  mkdir -p "$w/a" "$w/b"; cp "$src" "$w/a/x.$iext"; cp "$src" "$w/b/x.$iext"
  # (a mesh tool's first colliding output, in sorted order, is the MTL beside its OBJ)
  clash=$w/o/x$suffix.$ext; [ "$kind" = mesh ] && [ "$ext" = obj ] && clash=$w/o/x$suffix.mtl
  run 1 "$clash" "$tool batch collision" -- "$T" -j 2 --out-dir "$w/o" "$w/a/x.$iext" "$w/b/x.$iext"
  grep -q "both $w/a/x.$iext and $w/b/x.$iext would write it" "$tmp/err" && ok || fail "$tool collision: $(cat "$tmp/err")"
  [ -z "$(ls -A "$w/o")" ] && ok || fail "$tool collision: written: $(ls -A "$w/o")"
  # --json under -q: one valid JSON line per input, the failed one with its error
  run 1 "" "$tool -q --json GOOD MISSING" -- "$T" -q --json --out-dir "$w/j" "$w/a/x.$iext" "$w/nothere.$iext"
  python3 - "$tmp/out" "$w/nothere.$iext" "$w/a/x.$iext" <<'PY' && ok || fail "$tool -q --json: $(head -c 300 "$tmp/out")"
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
bad = [l for l in lines if l.get("input") == sys.argv[2]]
good = [l for l in lines if l.get("input") == sys.argv[3]]
assert len(lines) == 2 and len(bad) == 1 and len(good) == 1, lines
assert sys.argv[2] in bad[0]["error"] and "error" not in good[0] and good[0].get("output"), lines
PY
  # an existing output that is a FIFO (with -u too, which reads outputs): refused, no hang
  mkfifo "$w/fifo.$ext"
  run 1 "$w/fifo.$ext" "$tool -o FIFO" -- "$T" "$w/in.$ext" -o "$w/fifo.$ext"
  # (-u reads existing outputs through tools/uptodate.c, shared by the tools that take it)
  if [ "$has_u" = yes ]; then run 1 "$w/fifo.$ext" "$tool -u -o FIFO" -- "$T" -u "$w/in.$ext" -o "$w/fifo.$ext"; fi
  # a read-only existing output: refused naming it, kept; a symlink output: the
  # link replaced by the new file, its target untouched
  echo keep > "$w/ro.$ext"; chmod 444 "$w/ro.$ext"
  run 1 "$w/ro.$ext" "$tool -o READ-ONLY" -- "$T" "$src" -o "$w/ro.$ext"
  grep -q "read-only" "$tmp/err" && [ "$(cat "$w/ro.$ext")" = keep ] && ok || fail "$tool read-only output: $(cat "$tmp/err")"
  echo target > "$w/target.$ext"; ln -s "target.$ext" "$w/sym.$ext"
  run 0 "" "$tool -o SYMLINK" -- "$T" -q "$src" -o "$w/sym.$ext"
  [ "$(cat "$w/target.$ext")" = target ] && [ ! -L "$w/sym.$ext" ] && [ -s "$w/sym.$ext" ] && ok ||
    fail "$tool -o SYMLINK: the target changed or the link kept"
  no_tmp "$w" "$tool overwrites"

  # ---- faults --------------------------------------------------------------------
  f=$tmp/fault/$tool; mkdir -p "$f"
  # a signal mid-write, with an older output present: the old one intact; after
  # SIGTERM, SIGHUP, SIGINT no temporary file; after kill -9 the old one intact
  for sig in TERM HUP INT KILL; do
    [ "$slow" = - ] && break
    echo old > "$f/out.$slow"
    # (bash starts background jobs with SIGINT ignored; env gives it back;
    # TK_TEST_FAULT=stop:1 stops the tool once its first temporary file is
    # written, so the signal lands there whatever the machine's speed)
    TK_TEST_FAULT=stop:1 env --default-signal=INT "$T" -q "$tmp/noise.png" -o "$f/out.$slow" 2>"$tmp/err" &
    pid=$!
    for _ in $(seq 1 6000); do
      st=$(ps -o stat= -p $pid 2>/dev/null) || break
      case $st in T*) break ;; esac
      sleep 0.01
    done
    if [ -z "$(find "$f" -name '.texkit.tmp-*' | head -1)" ]; then
      fail "$tool SIG$sig: no temporary file when it stopped (state '$st')"
      kill -KILL $pid 2>/dev/null; wait $pid; continue
    fi
    kill -$sig $pid 2>/dev/null; [ $sig = KILL ] || kill -CONT $pid 2>/dev/null
    wait $pid; rc=$?
    # stopped before its output was put in place: the old one intact
    [ "$(cat "$f/out.$slow")" = old ] && ok || fail "$tool SIG$sig: the old output was replaced"
    want=$((128 + $(kill -l $sig))); [ $rc -eq $want ] && ok || fail "$tool SIG$sig: exit $rc, wanted $want"
    if [ $sig != KILL ]; then no_tmp "$f" "$tool SIG$sig"; fi
    sanitizer_quiet "$tool SIG$sig"
    find "$f" -name '.texkit.tmp-*' -delete
  done
  # past a file-size limit: a message naming the output, exit 1, nothing left
  for e in $limited; do
    o=$f/limited.$e
    run 1 "$o" "$tool ulimit -f -o .$e" -- bash -c 'ulimit -f 64; exec "$@"' limit "$T" "$tmp/noise.png" -o "$o"
    [ -e "$o" ] && fail "$tool ulimit -f .$e: output written" || ok
    no_tmp "$f" "$tool ulimit -f .$e"
  done
  echo "$tool: $passes passed, $fails failed so far"
done <<< "$tools"
finish "bad inputs"
