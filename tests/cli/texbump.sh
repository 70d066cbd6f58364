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
expect 2 -- "$tool" --strength abc a.png -o b.png;      has "$err" "--strength wants"
expect 2 -- "$tool" --height-range abc a.png -o b.png;  has "$err" "--height-range wants"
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
# the default strength of a normal map: 16 texels of height for the value
# range (a photo's map is not flat): the ramp's interior slope 16/64 a texel
# gives red 0.5 - 0.5 * 0.25 / sqrt(1.0625) = 0.379 (24820 of 65535)
oiiotool "$tmp/ramp_n.png" --cut 32x32+16+16 -o "$tmp/ramp_n_mid.png"
r=$(avg "$tmp/ramp_n_mid.png" 0)
[ "$(lt 24500 "$r")" = 1 ] && [ "$(lt "$r" 25100)" = 1 ] && ok || fail "default strength: ramp's red $r, not 24820"
expect 0 -- "$tool" --json "$tmp/ramp.png" -o "$tmp/ramp_n2.png"; has "$out" '"height_range":16'
expect 0 -- "$tool" --json --to height "$tmp/ramp_n.png" -o "$tmp/ramp_h.exr"; has "$out" '"height_range":16'
expect 0 -- "$tool" --json --to slopes "$tmp/ramp.png" -o "$tmp/ramp_s1.exr"; has "$out" '"height_range":1,'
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

# a side output that cannot be written is refused before the main one is
# touched (the normal map was replaced, then the preview failed)
echo OLD > "$tmp/keep_n.png"
expect 1 -- "$tool" --strength 8 "$data/height.png" -o "$tmp/keep_n.png" --preview "$tmp/nodir/p.png"
has "$err" "nodir/p.png: its folder does not exist"
[ "$(cat "$tmp/keep_n.png")" = OLD ] && ok || fail "the main output was replaced although the preview could not be written"
# and a side output that fails while being written (a full disk: here a
# 40 kB file size limit, SIGXFSZ ignored so that writes fail with EFBIG): the
# sides are written before the main output, so the 70 kB roughness chain
# fails first and the old 11 kB normal map stays
echo OLD > "$tmp/keep2_n.png"
(trap '' XFSZ; ulimit -f 40; exec "$tool" --format u8 "$data/height.png" -o "$tmp/keep2_n.png" \
  --roughness "$tmp/keep2_r.exr") >/dev/null 2>"$tmp/xfsz.err"
rc=$?
[ "$rc" = 1 ] && [ "$(cat "$tmp/keep2_n.png")" = OLD ] && ok || fail "a failed side output after the main one: exit $rc, main $(head -c 4 "$tmp/keep2_n.png" | od -c | head -1)"
has "$(cat "$tmp/xfsz.err")" "keep2_r.exr"
expect 0 -- "$tool" --format u8 "$data/height.png" -o "$tmp/keep2_n.png" --roughness "$tmp/keep2_r.exr"
[ "$(ls -A "$tmp" | grep -c '^\.')" = 0 ] && ok || fail "temporary files left: $(ls -A "$tmp" | grep '^\.')"

# --preview is lit from the upper left: a raised square's top and left edges
# come out brighter than its bottom and right ones
band() { oiiotool "$1" --crop "$2" --printstats 2>/dev/null | awk '/Stats Avg/ {print $3}'; }
oiiotool --pattern constant:color=0 64x64 1 --box:color=1:fill=1 16,16,47,47 --blur 7x7 -d uint16 -o "$tmp/square.png"
expect 0 -- "$tool" --strength 8 "$tmp/square.png" -o "$tmp/square_n.png" --preview "$tmp/square_lit.png"
top=$(band "$tmp/square_lit.png" 32x12+16+10) bottom=$(band "$tmp/square_lit.png" 32x12+16+42)
left=$(band "$tmp/square_lit.png" 12x32+10+16) right=$(band "$tmp/square_lit.png" 12x32+42+16)
[ "$(lt "$bottom" "$top")" = 1 ] && [ "$(lt "$right" "$left")" = 1 ] && ok ||
  fail "preview light: top $top bottom $bottom left $left right $right"
# the same relief with --flip-y: the map stores -Y, the preview still shows a
# raised square (it once lit a DirectX map as a crater)
expect 0 -- "$tool" --strength 8 --flip-y "$tmp/square.png" -o "$tmp/square_dx.png" --preview "$tmp/square_dx_lit.png"
top=$(band "$tmp/square_dx_lit.png" 32x12+16+10) bottom=$(band "$tmp/square_dx_lit.png" 32x12+16+42)
[ "$(lt "$bottom" "$top")" = 1 ] && ok || fail "--flip-y preview light: top $top bottom $bottom"

# --to bumpslopes: maketx's six channels, mip-mapped; with maketx's Sobel
# filter (and its clamped borders, our default) the values are maketx's, at
# every level whose size halves evenly (maketx filters odd sizes otherwise),
# in float (-d float, --format f32) and in the half both store 16-bit input as
oiiotool --pattern noise:type=gaussian:mean=0.5:stddev=0.1:seed=3 96x80 1 --blur 5x5 -d uint16 -o "$tmp/noise.png"
expect 0 -- "$tool" --to bumpslopes --filter sobel --format f32 "$tmp/noise.png" -o "$tmp/noise_bs.exr"
has "$(iinfo -v "$tmp/noise_bs.exr")" "channel list: b0_h, b1_dhds, b2_dhdt, b3_dhds2, b4_dhdt2, b5_dh2dsdt"
has "$(iinfo -v "$tmp/noise_bs.exr")" "MIP-map levels: 96x80 48x40 24x20 12x10 6x5 3x2 1x1"
maketx -d float --bumpslopes "$tmp/noise.png" -o "$tmp/noise_mk.exr" >/dev/null 2>&1
expect 0 -- "$tool" --to bumpslopes --filter sobel "$tmp/noise.png" -o "$tmp/noise_bs16.exr"
has "$(iinfo "$tmp/noise_bs16.exr")" "6 channel, half openexr"
maketx --bumpslopes "$tmp/noise.png" -o "$tmp/noise_mk16.exr" >/dev/null 2>&1
for level in 0 1 2 3 4; do
  d=$(oiiotool "$tmp/noise_bs.exr" --selectmip $level "$tmp/noise_mk.exr" --selectmip $level --diff --fail 1e-6 2>&1)
  has "$d" "PASS"
  d=$(oiiotool "$tmp/noise_bs16.exr" --selectmip $level "$tmp/noise_mk16.exr" --selectmip $level --diff --fail 1e-6 2>&1)
  has "$d" "PASS"
done
expect 2 -- "$tool" --to bumpslopes "$tmp/noise.png" -o "$tmp/noise_bs.tif"; has "$err" "6 channels"

# --detail: one unblurred scale of weight 1 is the plain map; a blur smooths it
expect 0 -- "$tool" "$tmp/noise.png" -o "$tmp/noise_n.png"
expect 0 -- "$tool" --detail 0:1 "$tmp/noise.png" -o "$tmp/noise_d1.png"
cmp -s "$tmp/noise_n.png" "$tmp/noise_d1.png" && ok || fail "--detail 0:1 differs from the plain map"
expect 0 -- "$tool" --detail 0:0.25,3:0.75 "$tmp/noise.png" -o "$tmp/noise_d2.png"
sd() { oiiotool "$1" --printstats 2>/dev/null | awk '/Stats StdDev/ {print $3}'; }
[ "$(lt "$(sd "$tmp/noise_d2.png")" "$(sd "$tmp/noise_n.png")")" = 1 ] && ok || fail "--detail with a blur is not smoother"
expect 2 -- "$tool" --detail 2 "$tmp/noise.png" -o "$tmp/x.png"; has "$err" "--detail wants"
expect 2 -- "$tool" --detail 1:1,2:1,3:1,4:1,5:1 "$tmp/noise.png" -o "$tmp/x.png"; has "$err" "up to 4"

# --roughness: a mip-mapped Toksvig roughness; level 0's normals are unit
# (the base alpha), the 1x1 level's mean normal of a bumpy map is short
expect 0 -- "$tool" --strength 40 --roughness "$tmp/rough.exr" "$tmp/noise.png" -o "$tmp/noise_n40.png"
has "$(iinfo -v "$tmp/rough.exr")" "MIP-map levels: 96x80 48x40"
r0=$(oiiotool "$tmp/rough.exr" --selectmip 0 --printstats 2>/dev/null | awk '/Stats Max/ {print $3}')
r6=$(oiiotool "$tmp/rough.exr" --selectmip 6 --printstats 2>/dev/null | awk '/Stats Avg/ {print $3}')
[ "$(lt "$r0" 0.002)" = 1 ] && [ "$(lt 0.05 "$r6")" = 1 ] && ok || fail "roughness: level 0 up to $r0, 1x1 $r6"
expect 0 -- "$tool" --strength 40 --roughness "$tmp/rough5.exr" --roughness-base 0.5 --roughness-as perceptual \
  "$tmp/noise.png" -o "$tmp/noise_n40.png"
r0=$(oiiotool "$tmp/rough5.exr" --selectmip 0 --printstats 2>/dev/null | awk '/Stats Avg/ {print $3}')
[ "$(lt 0.7070 "$r0")" = 1 ] && [ "$(lt "$r0" 0.7073)" = 1 ] && ok || fail "roughness base 0.5 as perceptual: $r0"
expect 2 -- "$tool" --roughness-as shiny "$tmp/noise.png" -o "$tmp/x.png"; has "$err" "--roughness-as wants"
expect 2 -- "$tool" --to slopes --roughness "$tmp/r.exr" "$tmp/noise.png" -o "$tmp/x.exr"; has "$err" "--to normal"

# --format u8 on 16-bit heights: an 8-bit map
expect 0 -- "$tool" --format u8 "$tmp/noise.png" -o "$tmp/noise_n8.png"
has "$(iinfo "$tmp/noise_n8.png")" "3 channel, uint8 png"

# bad input: NaN heights refused with the file named, nothing written
oiiotool --pattern constant:color=nan 8x8 1 -d float -o "$tmp/nan.exr"
expect 1 -- "$tool" "$tmp/nan.exr" -o "$tmp/nan_n.png"
has "$(echo "$err" | head -1)" "texbump: $tmp/nan.exr: "; has "$err" "NaN"
[ ! -e "$tmp/nan_n.png" ] && ok || fail "a NaN input left an output"

finish texbump
