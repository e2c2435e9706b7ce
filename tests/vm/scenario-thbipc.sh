# Guest scenario (busybox sh, run by tests/vm/init inside the VM as /vm/scenario.sh).
#
# The real SocketCAN path end to end, with the commands agreed with the runtime:
#   nominal: thbip-simctl serve on vcan0 in the background, `thbipc run BUNDLE --can vcan0 --log`,
#            expect exit 0, a `run summary:` and a candump -L log with frames; simctl exits 0.
#   fault:   simctl injects lost feedback of a joint; expect exit 3 (controlled stop) and FAULT shown.
#   sigint:  a real SIGINT to `thbipc run` mid-walk; expect exit 4, a controlled stop and holding.
#   walk:    like nominal, on /vm/walk.thb (a mission the host compiled with `thbipc build`).
# Every case prints `CASE <name>: PASS` or `CASE <name>: FAIL <why>`; the exit status is the number of
# failed cases. Everything a case produced lands in /out/<case>/, which the host gets back.
#
# Settings from /vm/env (written by the host): VM_IFACE, VM_RUN_ARGS, VM_SIM_ARGS, VM_FAULT_INJECT,
# VM_FAULT_EXPECT, VM_SIGINT_AFTER, VM_CASES, VM_WARMUP. /vm/bundle.thb is used when the host
# supplied one, else simctl's fixture bundle.

failed=0
iface=${VM_IFACE:-vcan0}
fault_expect=${VM_FAULT_EXPECT:-feedback lost}

# Lines of the form `(1700000000.000000) vcan0 080#0100` (candump -L).
count_frames() {
    grep -cE "^\([0-9]+\.[0-9]+\) $iface [0-9A-Fa-f]{3,8}#" "$1" 2>/dev/null
}

# Wait until simctl has a CAN socket bound (its receive filters appear in /proc/net/can/rcvlist_*,
# and nothing else is on the bus now), so `thbipc run`'s precheck never races the controllers'
# start-up. 1 if simctl died first; after ~5 s carry on anyway (the precheck has its own timeout).
wait_for_listener() {
    i=0
    while [ $i -lt 50 ]; do
        kill -0 "$1" 2>/dev/null || return 1
        cat /proc/net/can/rcvlist_* 2>/dev/null | grep -qE "^ +$iface +[0-9A-Fa-f]+ +[0-9A-Fa-f]+ " && return 0
        usleep 100000
        i=$((i + 1))
    done
    echo "=== warning: no CAN receiver of thbip-simctl visible on $iface after 5 s"
    return 0
}

pass() { echo "CASE $1: PASS"; }
fail() {
    echo "CASE $1: FAIL $2"
    failed=$((failed + 1))
}

show() { # file, lines
    echo "----- $1 (last ${2} lines) -----"
    tail -n "$2" "$1" 2>/dev/null
    echo "-----"
}

# run_case NAME EXPECTED_RUN_EXIT SIM_EXTRA_ARGS [SIGINT_AFTER_S]
# A pass needs: the expected exit status, a `run summary:`, a candump -L log holding exactly the frames
# the summary counts (sent + received, both > 0); for exit 0 every sample played, simctl exit 0 and no
# fault; for a fault case FAULT shown and the controlled stop caused by `$fault_expect`; for the Ctrl-C
# case (a real SIGINT mid-walk) the interrupted-and-holding summary, some but not all samples played
# and simctl exit 0.
run_case() {
    name=$1
    want=$2
    sim_extra=$3
    sigint_after=${4:-}
    dir=/out/$name
    mkdir -p "$dir"
    echo "=== case $name: thbip-simctl serve --can $iface --idle-exit 2 $VM_SIM_ARGS $sim_extra"
    # shellcheck disable=SC2086 # argument lists are meant to split
    thbip-simctl serve --can "$iface" --idle-exit 2 $VM_SIM_ARGS $sim_extra >"$dir/simctl.txt" 2>&1 &
    sim=$!
    if ! wait_for_listener "$sim"; then
        wait "$sim"
        fail "$name" "thbip-simctl exited before the run (exit $?)"
        show "$dir/simctl.txt" 30
        return
    fi
    echo "=== case $name: thbipc run $bundle --can $iface --log $dir/run.log $VM_RUN_ARGS"
    start=$(cut -d' ' -f1 /proc/uptime)
    # shellcheck disable=SC2086
    thbipc run "$bundle" --can "$iface" --log "$dir/run.log" $VM_RUN_ARGS >"$dir/run.txt" 2>"$dir/run.err" &
    run=$!
    if [ -n "$sigint_after" ]; then
        sleep "$sigint_after"
        echo "=== case $name: kill -INT thbipc after $sigint_after s"
        kill -INT "$run"
    fi
    wait "$run"
    run_rc=$?
    end=$(cut -d' ' -f1 /proc/uptime)
    [ "$name" = nominal ] && nominal_s=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.2f", b - a }')
    wait "$sim"
    sim_rc=$?
    frames=$(count_frames "$dir/run.log")
    frames=${frames:-0}
    echo "$run_rc" >"$dir/run.exit"
    echo "$sim_rc" >"$dir/simctl.exit"
    echo "=== case $name: run exit $run_rc (want $want), simctl exit $sim_rc, $frames frames logged, run took $start..$end s uptime"
    sed -n '/^run summary:/,$p' "$dir/run.txt"

    # From the summary: `samples played P/N` and `frames sent S, received R`.
    played=$(sed -n 's/.*samples played \([0-9]*\)\/\([0-9]*\).*/\1 \2/p' "$dir/run.txt" | head -n 1)
    sent=$(sed -n 's/.*frames sent \([0-9]*\), received \([0-9]*\).*/\1/p' "$dir/run.txt" | head -n 1)
    received=$(sed -n 's/.*frames sent \([0-9]*\), received \([0-9]*\).*/\2/p' "$dir/run.txt" | head -n 1)
    stop_line=$(grep -m 1 'fault at .*-> controlled stop' "$dir/run.txt")

    why=""
    [ "$run_rc" = "$want" ] || why="$why thbipc run exited $run_rc, expected $want;"
    grep -q '^run summary:' "$dir/run.txt" || why="$why no 'run summary:' on stdout;"
    [ "$frames" -gt 0 ] || why="$why no candump -L frames in the --log file;"
    if [ -n "$sent" ] && [ -n "$received" ]; then
        [ "$sent" -gt 0 ] && [ "$received" -gt 0 ] || why="$why summary: sent $sent, received $received frames;"
        # --log records every frame sent and received, so the log and the counters must agree.
        [ "$frames" = $((sent + received)) ] || why="$why log has $frames frames, summary says $sent sent + $received received;"
    else
        why="$why no 'frames sent S, received R' in the summary;"
    fi
    if [ "$want" = 0 ]; then
        set -- $played
        [ $# = 2 ] && [ "$2" -gt 0 ] && [ "$1" = "$2" ] || why="$why not every sample played (${played:-no 'samples played' line});"
        [ "$sim_rc" = 0 ] || why="$why thbip-simctl exited $sim_rc, expected 0;"
        [ -z "$stop_line" ] || why="$why a fault stopped it: $stop_line;"
    elif [ "$want" = 4 ]; then
        grep -q '^run summary: interrupted (Ctrl-C), controlled stop, holding' "$dir/run.txt" ||
            why="$why summary does not say 'interrupted (Ctrl-C), controlled stop, holding';"
        set -- $played
        [ $# = 2 ] && [ "$1" -gt 0 ] && [ "$1" -lt "$2" ] || why="$why not stopped mid-walk (${played:-no 'samples played' line});"
        [ "$sim_rc" = 0 ] || why="$why thbip-simctl exited $sim_rc, expected 0;"
    else
        cat "$dir/run.txt" "$dir/run.err" "$dir/run.log" 2>/dev/null | grep -q FAULT ||
            why="$why no FAULT in the run's output or log;"
        case $stop_line in
            *"$fault_expect"*) ;;
            *) why="$why the controlled stop was not caused by '$fault_expect' (${stop_line:-no controlled-stop fault line});" ;;
        esac
    fi
    if [ -z "$why" ]; then
        pass "$name"
    else
        fail "$name" "$why"
        show "$dir/run.txt" 40
        show "$dir/run.err" 40
        show "$dir/simctl.txt" 40
        show "$dir/run.log" 10
    fi
}

if [ -f /vm/bundle.thb ]; then
    bundle=/vm/bundle.thb
else
    bundle=/tmp/demo.thb
    if ! thbip-simctl fixture-bundle "$bundle" >/out/fixture.txt 2>&1; then
        cat /out/fixture.txt
        echo "CASE fixture: FAIL thbip-simctl fixture-bundle exited non-zero"
        exit 1
    fi
fi
echo "=== bundle: $bundle ($(wc -c <"$bundle") bytes)"

# Warm-up (not asserted): under TCG the first execution of any code is translated first, so a cold
# `thbipc run` and a cold `thbip-simctl` answer their first cycles tens of ms late, which (with the
# realtime guest clock) tripped the deadline and feedback watchdogs before anything moved. Translations are keyed by guest-physical
# page and the binaries stay in the page cache, so one short exchange over vcan0 (precheck, enable,
# ramp, play, Ctrl-C stop) makes every code path of both warm for the cases below.
if [ "${VM_WARMUP:-1}" = 1 ]; then
    mkdir -p /out/warmup
    # shellcheck disable=SC2086
    thbip-simctl serve --can "$iface" --idle-exit 1 $VM_SIM_ARGS >/out/warmup/simctl.txt 2>&1 &
    sim=$!
    wait_for_listener "$sim"
    # shellcheck disable=SC2086
    thbipc run "$bundle" --can "$iface" $VM_RUN_ARGS >/out/warmup/run.txt 2>&1 &
    run=$!
    sleep 3
    kill -INT "$run" 2>/dev/null
    wait "$run"
    rc=$?
    wait "$sim"
    echo "=== warm-up (not asserted): thbipc run --can, SIGINT after 3 s: exit $rc, $(sed -n 's/^run summary: //p' /out/warmup/run.txt)"
fi

for c in ${VM_CASES:-nominal fault sigint}; do
    case $c in
        nominal) run_case nominal 0 "" ;;
        walk)
            if [ -f /vm/walk.thb ]; then
                fixture=$bundle
                bundle=/vm/walk.thb
                echo "=== walk bundle: $bundle ($(wc -c <"$bundle") bytes)"
                run_case walk 0 ""
                bundle=$fixture
            else
                fail walk "no /vm/walk.thb (the host builds it from THBIPC_VM_WALK)"
            fi
            ;;
        fault) run_case fault 3 "--inject ${VM_FAULT_INJECT:-lost-feedback:l_knee@1.0}" ;;
        # Mid-walk: half the nominal run's length (whatever the clock mode and speed), else 2 s.
        sigint) run_case sigint 4 "" "${VM_SIGINT_AFTER:-$(awk -v d="${nominal_s:-4}" 'BEGIN { printf "%.2f", d / 2 }')}" ;;
        *) fail "$c" "unknown case (VM_CASES)" ;;
    esac
done
exit "$failed"
