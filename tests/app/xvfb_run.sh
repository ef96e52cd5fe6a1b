#!/bin/bash
# usage: xvfb_run.sh COMMAND [ARGS...]
# Runs COMMAND on a private Xvfb (1280x800x24), as `xvfb-run -a` did, without its two races:
# - xvfb-run waits for the server's "ready" SIGUSR1 with `wait`; a signal that arrives before
#   the shell reaches `wait` (the shell descheduled for the ~0.1 s the server takes to start, on
#   a loaded machine) has its trap run at once and `wait` then blocks until the server exits:
#   the test hangs until ctest's timeout (the one-off viewer_unreadable_model failure of session
#   7 under load 5-8, a short test that otherwise never fails);
# - `-a` picks the display number from the /tmp/.X*-lock files, racing other tests started at
#   the same moment.
# Here the server picks a free display itself (-displayfd) and writes its number to a file
# when it accepts connections; the script polls that file, so nothing depends on timing.
set -u
dir=$(mktemp -d -t surfmend-xvfb.XXXXXX)
pid=
cleanup() {
    if [ -n "$pid" ]; then
        kill "$pid" 2>/dev/null
        wait "$pid" 2>/dev/null
    fi
    rm -rf "$dir"
}
trap cleanup EXIT
trap 'exit 143' TERM INT HUP # a timeout's kill still stops the server (through the EXIT trap)
Xvfb -displayfd 3 -screen 0 1280x800x24 -nolisten tcp 3>"$dir/display" 2>"$dir/xvfb.log" &
pid=$!
for _ in $(seq 1 1200); do # up to 120 s on a very loaded machine
    [ -s "$dir/display" ] && break
    if ! kill -0 "$pid" 2>/dev/null; then
        echo "xvfb_run.sh: Xvfb did not start:" >&2
        cat "$dir/xvfb.log" >&2
        exit 1
    fi
    sleep 0.1
done
if [ ! -s "$dir/display" ]; then
    echo "xvfb_run.sh: Xvfb gave no display in 120 s" >&2
    exit 1
fi
display=$(head -n 1 "$dir/display")
DISPLAY=":$display" "$@"
