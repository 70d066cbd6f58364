#!/usr/bin/env bash
# texbump run as a user runs it; the files checked with OpenImageIO's
# oiiotool and iinfo (openimageio-tools, which scripts/setup.sh installs).
# usage: texbump.sh TEXBUMP DATA_DIR TMP
set -u
tool=$1 data=$2 tmp=$3/cli-texbump.$$
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/lib.sh"
for t in oiiotool iinfo; do command -v $t >/dev/null || { echo "texbump.sh: $t is missing (openimageio-tools)"; exit 1; }; done
# the mean of channel C (0-based) of FILE, from oiiotool's statistics
avg() { oiiotool "$1" --printstats 2>/dev/null | awk -v c=$(($2 + 3)) '/Stats Avg/ {print $c}'; }
# 1 when A < B, else 0
lt() { awk -v a="$1" -v b="$2" 'BEGIN {print (a < b) ? 1 : 0}'; }

expect 0 -- "$tool" --help; has "$out" "usage: texbump"; has "$out" "--flip-y"
expect 2 -- "$tool";                                     has "$err" "no input"
expect 2 -- "$tool" --filter prewitt a.png -o b.png;    has "$err" "--filter wants"
expect 2 -- "$tool" --to bumps a.png -o b.png;          has "$err" "--to wants"
expect 2 -- "$tool" --to slopes a.png -o b.png;         has "$err" "slopes are signed"
expect 2 -- "$tool" --strength -1 a.png -o b.png;       has "$err" "positive number"
expect 1 -- "$tool" "$tmp/missing.png" -o "$tmp/b.png"; has "$err" "missing.png"
[ ! -e "$tmp/b.png" ] && ok || fail "an output was written for a missing input"

# a 16-bit ramp rising toward +x: red below 0.5, green exactly 0.5 (+Y), blue
# near 1, 16 bits kept; rising toward the top: green below 0.5, above with --flip-y
oiiotool --pattern fill:left=0:right=1 64x64 1 -d uint16 -o "$tmp/ramp.png"
oiiotool --pattern fill:top=1:bottom=0 64x64 1 -d uint16 -o "$tmp/vramp.png"
expect 0 -- "$tool" "$tmp/ramp.png" -o "$tmp/ramp_n.png"; has "$out" "-> normal"
has "$(iinfo "$tmp/ramp_n.png")" "3 channel, uint16 png"
r=$(avg "$tmp/ramp_n.png" 0) g=$(avg "$tmp/ramp_n.png" 1)
[ "$(lt "$r" 32700)" = 1 ] && [ "$g" = "32768.00" ] && ok || fail "ramp toward +x: red $r, green $g"
expect 0 -- "$tool" "$tmp/vramp.png" -o "$tmp/vramp_n.png"
expect 0 -- "$tool" --flip-y "$tmp/vramp.png" -o "$tmp/vramp_dx.png"
g=$(avg "$tmp/vramp_n.png" 1) gdx=$(avg "$tmp/vramp_dx.png" 1)
[ "$(lt "$g" 32700)" = 1 ] && [ "$(lt 32836 "$gdx")" = 1 ] && ok || fail "ramp toward the top: green $g, flipped $gdx"

# --out-dir names, 8-bit in 8-bit out, --json
oiiotool --pattern fill:left=0:right=1 32x32 1 -d uint8 -o "$tmp/ramp8.png"
expect 0 -- "$tool" --json --out-dir "$tmp/outdir" "$tmp/ramp8.png" "$tmp/ramp.png"
has "$out" '"to":"normal"'; has "$out" '"output":"'"$tmp"'/outdir/ramp8_normal.png"'
has "$(iinfo "$tmp/outdir/ramp8_normal.png")" "3 channel, uint8 png"
has "$(iinfo "$tmp/outdir/ramp_normal.png")" "uint16 png"

# signed float normals and slopes in EXR
expect 0 -- "$tool" "$tmp/ramp.png" -o "$tmp/ramp_n.exr"
has "$(iinfo "$tmp/ramp_n.exr")" "3 channel, float openexr"
expect 0 -- "$tool" --to slopes "$tmp/ramp.png" -o "$tmp/ramp_s.exr"
has "$(iinfo "$tmp/ramp_s.exr")" "2 channel"
s=$(avg "$tmp/ramp_s.exr" 0)
[ "$(lt 0.0150 "$s")" = 1 ] && [ "$(lt "$s" 0.0157)" = 1 ] && ok || fail "slope of a ramp of 1/64 a texel: $s"

# height -> normal -> height (float): the same height but for a constant
expect 0 -- "$tool" --wrap repeat --strength 8 "$data/height.png" -o "$tmp/h_n.exr" --preview "$tmp/h_preview.png"
has "$(iinfo "$tmp/h_preview.png")" "128 x  128, 1 channel, uint8 png"
expect 0 -- "$tool" --to height --wrap repeat --strength 8 "$tmp/h_n.exr" -o "$tmp/h_back.exr"
sd=$(oiiotool "$data/height.png" -d float "$tmp/h_back.exr" --sub --printstats 2>/dev/null | awk '/Stats StdDev/ {print $3}')
[ "$(lt "$sd" 0.001)" = 1 ] && ok || fail "height -> normal -> height: the difference varies by $sd"

# --preview is lit from the upper left: a raised square's top and left edges
# come out brighter than its bottom and right ones
band() { oiiotool "$1" --crop "$2" --printstats 2>/dev/null | awk '/Stats Avg/ {print $3}'; }
oiiotool --pattern constant:color=0 64x64 1 --box:color=1:fill=1 16,16,47,47 --blur 7x7 -d uint16 -o "$tmp/square.png"
expect 0 -- "$tool" --strength 8 "$tmp/square.png" -o "$tmp/square_n.png" --preview "$tmp/square_lit.png"
top=$(band "$tmp/square_lit.png" 32x12+16+10) bottom=$(band "$tmp/square_lit.png" 32x12+16+42)
left=$(band "$tmp/square_lit.png" 12x32+10+16) right=$(band "$tmp/square_lit.png" 12x32+42+16)
[ "$(lt "$bottom" "$top")" = 1 ] && [ "$(lt "$right" "$left")" = 1 ] && ok ||
  fail "preview light: top $top bottom $bottom left $left right $right"

# bad input: NaN heights refused with the file named, nothing written
oiiotool --pattern constant:color=nan 8x8 1 -d float -o "$tmp/nan.exr"
expect 1 -- "$tool" "$tmp/nan.exr" -o "$tmp/nan_n.png"
has "$(echo "$err" | head -1)" "texbump: $tmp/nan.exr: "; has "$err" "NaN"
[ ! -e "$tmp/nan_n.png" ] && ok || fail "a NaN input left an output"

finish texbump
