# Helpers for the tool tests, sourced by tests/cli/*.sh (set $tmp first).
fails=0 passes=0
ok()   { passes=$((passes + 1)); }
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
# expect CODE -- command...: runs it, keeps stdout/stderr in $out/$err
expect() {
  local want=$1; shift; shift
  "$@" >"$tmp/out" 2>"$tmp/err" </dev/null
  local got=$?
  out=$(cat "$tmp/out"); err=$(cat "$tmp/err")
  if [ "$got" -ne "$want" ]; then fail "exit $got, wanted $want: $* (stderr: $err)"; else ok; fi
}
has()   { case "$1" in *"$2"*) ok ;; *) fail "'$2' not in: $1" ;; esac; }
lacks() { case "$1" in *"$2"*) fail "'$2' unexpectedly in: $1" ;; *) ok ;; esac; }
# the closing line: "NAME: N passed, M failed", and the exit status
finish() {
  rm -rf "$tmp"
  echo "$1: $passes passed, $fails failed"
  [ "$fails" -eq 0 ]
}
