#!/bin/bash
# usage: expect_exit.sh CODE REGEX COMMAND [ARGS...]
# Runs COMMAND; passes if it exits with CODE and its stderr has exactly one line starting with
# "surfmend:", matching the extended regular expression REGEX.
set -u
expected=$1
pattern=$2
shift 2
err=$(mktemp)
trap 'rm -f "$err"' EXIT
"$@" >/dev/null 2>"$err"
code=$?
cat "$err" >&2
status=0
if [ "$code" -ne "$expected" ]; then
    echo "expect_exit: exit code $code, expected $expected" >&2
    status=1
fi
lines=$(grep -c '^surfmend:' "$err")
if [ "$lines" -ne 1 ]; then
    echo "expect_exit: $lines 'surfmend:' lines on stderr, expected one" >&2
    status=1
fi
if ! grep -Eq -- "$pattern" "$err"; then
    echo "expect_exit: stderr does not match /$pattern/" >&2
    status=1
fi
[ "$status" -eq 0 ] && echo "expect_exit: exit $code with the expected message"
exit "$status"
