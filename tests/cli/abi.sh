#!/usr/bin/env bash
# The shared libraries export the tk_ API and nothing else: no tk__ internal,
# no C++ library instance of the bridges; the OpenImageIO module exports its
# one entry point. No _init function is exported: they are inline in the
# headers, and an "old caller" (every public options struct and tk_ctx one
# field shorter, as an older header declared them) has nothing past its
# structs overwritten by their _init or by the calls that read them.
# usage: abi.sh INCLUDE_DIR CC TMP LIBTEXKIT_CORE LIBTEXKIT_IO [OIIO_MODULE]
set -u
include=$1 cc=$2 tmp=$3
shift 3
status=0
exported() { nm -D --defined-only "$1" | awk '$2 ~ /^[TtDdBbRrVvWwiu]$/ {print $3}' | sed 's/@.*//'; }
for lib in "$1" "$2"; do
  n=$(exported "$lib" | grep -c '^tk_[a-z]')
  bad=$(exported "$lib" | grep -v '^tk_[a-z]' | head -5)
  if [ -n "$bad" ]; then echo "$lib exports more than the API:"; echo "$bad"; status=1; fi
  [ "$n" -gt 10 ] || { echo "$lib: only $n tk_ symbols exported"; status=1; }
  inits=$(exported "$lib" | grep '_init$' | tr '\n' ' ')
  [ -z "$inits" ] || { echo "$lib exports _init functions that write the library's sizeof: $inits"; status=1; }
  echo "$lib: $n API symbols, nothing else"
done
if [ -n "${3:-}" ]; then
  got=$(exported "$3" | tr '\n' ' ')
  [ "$got" = "tk__oiio_api_get " ] || { echo "$3 exports: $got"; status=1; }
fi

# The old caller: a copy of the headers with the last field of every options
# struct and of tk_ctx removed (a member starts a line with two spaces; its
# comment's continuation lines are indented further).
rm -rf "$tmp/abi" && mkdir -p "$tmp/abi/old/texkit" || exit 1
for h in "$include"/texkit/*.h; do
  awk '
    /^typedef struct tk_[a-z_]* \{$/ { n = 0; inside = 1 }
    inside && /^\} tk_([a-z_]*_opts|ctx);$/ {
      for (i = 0; i < last; i++) print buf[i]
      print; inside = 0; next
    }
    inside && /^\} / { for (i = 0; i < n; i++) print buf[i]; print; inside = 0; next }
    inside { if ($0 ~ /^  [A-Za-z_]/) last = n; buf[n++] = $0; next }
    { print }' "$h" >"$tmp/abi/old/texkit/${h##*/}" || exit 1
done
structs=$(grep -ho '^} tk_[a-z_]*_opts;\|^} tk_ctx;' "$include"/texkit/*.h | sed 's/^} \(.*\);/\1/')
[ "$(echo "$structs" | wc -w)" -ge 14 ] || { echo "found only: $structs"; exit 1; }
# most structs of the old headers are smaller than today's (padding may hide a field)
sizes() {
  { echo '#include <stdio.h>'; echo '#include <texkit/texkit.h>'; echo 'int main(void) {'
    for s in $structs; do echo "  printf(\"$s %zu\\n\", sizeof($s));"; done; echo '}'; } >"$tmp/abi/sizes.c"
  "$cc" -std=c11 -I"$1" "$tmp/abi/sizes.c" -o "$tmp/abi/sizes" && "$tmp/abi/sizes"
}
sizes "$include" >"$tmp/abi/new.txt" && sizes "$tmp/abi/old" >"$tmp/abi/old.txt" || exit 1
join <(sort "$tmp/abi/old.txt") <(sort "$tmp/abi/new.txt") >"$tmp/abi/sizes.txt"
same=$(awk '$2 >= $3 {print $1}' "$tmp/abi/sizes.txt" | tr '\n' ' ')
smaller=$(awk '$2 < $3' "$tmp/abi/sizes.txt" | wc -l)
[ -z "$same" ] || echo "the same size without their last field (padding): $same"
[ "$smaller" -ge $(($(echo "$structs" | wc -w) / 2)) ] || { echo "the old headers are not older:"; cat "$tmp/abi/sizes.txt"; exit 1; }
{
  echo '#include <stdio.h>'
  echo '#include <string.h>'
  echo '#include <texkit/texkit.h>'
  echo 'static int bad;'
  echo '#define GUARDED(T, name) struct { T o; unsigned char guard[64]; } name; memset(&name, 0xa5, sizeof name)'
  echo 'static void check(const char *what, const unsigned char *g) {'
  echo '  for (int i = 0; i < 64; i++) if (g[i] != 0xa5) { printf("%s: byte %d past the old struct overwritten\n", what, i); bad = 1; return; }'
  echo '}'
  echo 'int main(void) {'
  for s in $structs; do
    init=${s}_init
    echo "  { GUARDED($s, g); $init(&g.o); check(\"$init\", g.guard);"
    echo "    if (g.o.size != sizeof g.o) { printf(\"$init: size %u, the old caller's sizeof is %zu\\n\", (unsigned)g.o.size, sizeof g.o); bad = 1; } }"
  done
  cat <<'C'
  /* the calls read the old structs as far as their size, and write nothing into them */
  GUARDED(tk_ctx, c); tk_ctx_init(&c.o); c.o.log = tk_log_discard;
  GUARDED(tk_mip_opts, m); tk_mip_opts_init(&m.o); m.o.filter = TK_MIP_FILTER_COUNT + 87;
  tk_image img;
  if (tk_image_alloc(&c.o, 8, 8, 1, TK_FORMAT_U8, &img)) { puts("tk_image_alloc failed"); return 1; }
  memset(img.data, 128, 64);
  tk_mip_chain chain;
  if (tk_mip_build(&c.o, &img, &m.o, &chain) != TK_ERR_INVALID_ARG) { puts("tk_mip_build took a bad filter"); bad = 1; }
  m.o.filter = TK_MIP_BOX;
  if (tk_mip_build(&c.o, &img, &m.o, &chain)) { puts("tk_mip_build failed"); bad = 1; }
  else tk_mip_chain_free(&c.o, &chain);
  tk_image_free(&c.o, &img);
  check("tk_ctx after the calls", c.guard);
  check("tk_mip_opts after the calls", m.guard);
  if (!bad) puts("old caller: nothing past its structs written");
  return bad;
}
C
} >"$tmp/abi/old_caller.c"
libdir=$(dirname "$1")
"$cc" -std=c11 -Wall -Werror ${TK_ABI_CFLAGS:-} -I"$tmp/abi/old" "$tmp/abi/old_caller.c" -o "$tmp/abi/old_caller" \
  -L"$libdir" -L"$(dirname "$2")" -Wl,-rpath,"$libdir" -Wl,-rpath,"$(dirname "$2")" -ltexkit_core -ltexkit_io -lm ||
  { echo "the old caller does not build"; exit 1; }
"$tmp/abi/old_caller" || status=1
exit $status
