#!/usr/bin/env bash
# The real SocketCAN path end to end: boots a small emulated VM whose kernel has CAN (this machine's
# kernel has none), creates vcan0 in it and runs `thbipc run BUNDLE --can vcan0` against the
# simulated-controller process `thbip-simctl serve` on vcan0 (the commands agreed with the runtime,
# see scenario-thbipc.sh).
#
# What it needs and where it gets it (cached in .cache/vm/, gitignored):
#   qemu-system-x86_64      installed from apt (qemu-system-x86); never downloaded here
#   Debian kernel 6.1 amd64 `apt-get download` of the package linux-image-amd64 depends on (generic
#                           flavour; it ships can.ko can-raw.ko can-dev.ko vcan.ko), else a pinned package
#   busybox-static          the same way; the VM's userland and the host's cpio
#   can-probe               tests/vm/can-probe.c, cc -static
#   thbipc, thbip-simctl    this workspace, static (crt-static), in target/vm/
#
# Usage: tests/vm/run-vcan-e2e.sh [--probe-only] [--scenario FILE]
#   --probe-only   no workspace build; boot the VM and prove vcan0 (or run --scenario without thbipc)
#   --scenario F   run guest script F (busybox sh) instead of scenario-thbipc.sh
# Environment (all optional):
#   THBIPC_VM_CACHE       download cache (default <repo>/.cache/vm)
#   THBIPC_VM_WORK        initramfs staging, static builds, VM output (default <repo>/target/vm)
#   THBIPC_VM_BIN_DIR     directory with prebuilt static thbipc and thbip-simctl (skips the cargo build)
#   THBIPC_VM_EXTRA_BINS  more static executables for the guest's /vm/bin (space-separated paths)
#   THBIPC_VM_BUNDLE      bundle copied in as /vm/bundle.thb (default: simctl's fixture bundle)
#   THBIPC_VM_WALK        mission for the `walk` case (default examples/straight_walk.walk; empty: no
#                         walk case): compiled on the host by the static thbipc, played like nominal
#   THBIPC_VM_CLOCK       icount (default: deterministic guest time) or realtime (see below)
#   THBIPC_VM_RUN_ARGS    extra arguments for `thbipc run` (default: none; realtime: "--speed 0.25")
#   THBIPC_VM_SIM_ARGS    extra arguments for `thbip-simctl serve` (default: none; realtime:
#                         "--sync-timeout-ms 200")
#   THBIPC_VM_CASES       guest cases to run (default "nominal fault sigint" + "walk" with a mission)
#   THBIPC_VM_SIGINT_AFTER  seconds after its start the sigint case sends SIGINT to thbipc (default:
#                         half the nominal case's duration)
#   THBIPC_VM_FAULT_INJECT  --inject value of the fault case (default lost-feedback:l_knee@1.0)
#   THBIPC_VM_FAULT_EXPECT  text the fault case's controlled-stop line must hold (default for
#                         lost-feedback:J: "feedback lost: no feedback from MC<can_node of J> ")
#   THBIPC_VM_WARMUP      1: a 3 s unasserted CAN exchange first, to warm TCG's code cache (default
#                         with the realtime clock only)
#   THBIPC_VM_TIMEOUT     seconds (guest time) the scenario may take (default 120); qemu is killed
#                         after 2 * that + 60 s of wall time
#   THBIPC_VM_KERNEL_PKG  kernel package to use instead of what linux-image-amd64 depends on
#   THBIPC_VM_QEMU        the qemu binary (default qemu-system-x86_64)
#   THBIPC_VM_SMP, THBIPC_VM_MEM  vCPUs (default 1) and MiB (default 512)
#   THBIPC_VM_APPEND      extra kernel command line
#   THBIPC_VM_QEMU_ARGS   extra qemu arguments (split on spaces)
#
# Exit status: 0 every case passed; 1 a case failed or the VM timed out (the test's fault);
#   2 usage; 3 "VM could not start" (no qemu, no kernel, no CAN in the VM: the machine's fault,
#   printed loudly); 4 the static build of the guest binaries failed.
set -euo pipefail

readonly EXIT_FAIL=1 EXIT_USAGE=2 EXIT_NO_VM=3 EXIT_BUILD=4
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
cache=${THBIPC_VM_CACHE:-$repo/.cache/vm}
work=${THBIPC_VM_WORK:-$repo/target/vm}
scenario_timeout=${THBIPC_VM_TIMEOUT:-120}
# qemu's wall-clock limit: the guest's time runs up to ~2x slower than the wall under icount on a loaded
# host, plus boot and shipping /out back.
timeout_s=$((2 * scenario_timeout + 60))
smp=${THBIPC_VM_SMP:-1}
# Guest clock. icount (default): guest time follows the executed instruction count (8 ns each, a
# 125 MIPS guest) and idle time is skipped, so the playback's deadlines and watchdogs see the same
# timing however loaded the host is; measured wake-up lateness p99 ~0.1 ms at full speed.
# realtime: guest time is host time; on a loaded 2-core host wake-ups came 25-35 ms late and tripped
# the watchdogs even at --speed 0.5, so that mode plays at --speed 0.25 with a 200 ms SYNC timeout.
clock=${THBIPC_VM_CLOCK:-icount}
case $clock in
    icount)
        clock_args="-icount shift=3,sleep=off"
        default_run_args=""
        default_sim_args=""
        default_warmup=0 # translation time is not guest time here
        ;;
    realtime)
        clock_args=""
        default_run_args="--speed 0.25"
        default_sim_args="--sync-timeout-ms 200"
        default_warmup=1
        ;;
    *) echo "run-vcan-e2e: THBIPC_VM_CLOCK must be icount or realtime" >&2; exit $EXIT_USAGE ;;
esac
mem=${THBIPC_VM_MEM:-512}
target=x86_64-unknown-linux-gnu

# The kernel package to use when apt-cache cannot say what linux-image-amd64 depends on.
readonly PINNED_KERNEL_PKG=linux-image-6.1.0-58-amd64

probe_only=0
scenario=
while [ $# -gt 0 ]; do
    case $1 in
        --probe-only) probe_only=1 ;;
        --scenario)
            [ $# -ge 2 ] || { echo "run-vcan-e2e: --scenario needs a file" >&2; exit $EXIT_USAGE; }
            scenario=$2
            shift
            ;;
        -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
        *) echo "run-vcan-e2e: unknown argument $1 (see --help)" >&2; exit $EXIT_USAGE ;;
    esac
    shift
done

t_start=$(date +%s.%N)
log() { echo "run-vcan-e2e: $*"; }
elapsed() { awk -v a="$t_start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }

no_vm() {
    {
        echo
        echo "################################################################################"
        echo "##  VM could not start: $*"
        echo "##  The SocketCAN end-to-end test did NOT run (exit $EXIT_NO_VM)."
        echo "################################################################################"
        echo
    } >&2
    exit $EXIT_NO_VM
}

build_failed() {
    echo "run-vcan-e2e: BUILD FAILED: $* (exit $EXIT_BUILD)" >&2
    exit $EXIT_BUILD
}

# ---------------------------------------------------------------------------------------------------
# Downloads (cached). One run at a time per cache and per work dir: concurrent runs would race.

mkdir -p "$cache/debs" "$work"
# The work dir (initramfs, VM output) for the whole run; the cache only while it is filled.
exec 8>"$work/.lock"
flock 8
exec 9>"$cache/.lock"
flock 9

qemu=${THBIPC_VM_QEMU:-qemu-system-x86_64}
command -v "$qemu" >/dev/null ||
    no_vm "$qemu not found (install it: apt-get update && apt-get install -y --no-install-recommends qemu-system-x86)"

# fetch_deb PACKAGE -> prints the path of the .deb in the cache (downloaded with apt-get, not installed)
fetch_deb() {
    local pkg=$1 deb
    deb=$(ls "$cache/debs/${pkg}"_*.deb 2>/dev/null | head -n 1 || true)
    if [ -n "$deb" ]; then
        echo "$deb"
        return 0
    fi
    if command -v apt-get >/dev/null && (cd "$cache/debs" && apt-get download -q "$pkg" >&2 2>"$cache/debs/apt.err"); then
        ls "$cache/debs/${pkg}"_*.deb | head -n 1
        return 0
    fi
    return 1
}

# extract_vmlinux BZIMAGE OUT: the ELF kernel inside a bzImage, kept only if it has a PVH entry
# (ELF note Xen/0x12) so that qemu can boot it directly.
extract_vmlinux() {
    local bz=$1 out=$2 off magic tool
    for magic in '\xfd7zXZ\x00:xz' '\x28\xb5\x2f\xfd:zstd' '\x1f\x8b\x08\x00:gzip'; do
        tool=${magic##*:}
        command -v "$tool" >/dev/null || continue
        for off in $(LC_ALL=C grep -obUaP "${magic%:*}" "$bz" 2>/dev/null | cut -d: -f1 | head -n 3); do
            tail -c +$((off + 1)) "$bz" | "$tool" -dc 2>/dev/null >"$out" || true
            if [ "$(head -c 4 "$out" | od -An -tx1 | tr -d ' \n')" = 7f454c46 ]; then
                if command -v readelf >/dev/null &&
                    case $(readelf -n "$out" 2>/dev/null) in *"Unknown note type: (0x00000012)"*) true ;; *) false ;; esac; then
                    return 0
                fi
                return 1
            fi
        done
    done
    return 1
}

# A fresh machine may have empty apt lists: refresh them once (as root) when something must be fetched.
apt_has() { case $(apt-cache policy "$1" 2>/dev/null) in *"Candidate: ("* | "") return 1 ;; *Candidate:*) return 0 ;; *) return 1 ;; esac; }
if { ! ls "$cache"/kernel/*/ok >/dev/null 2>&1 || ! ls "$cache"/debs/busybox-static_*.deb >/dev/null 2>&1; } &&
    command -v apt-get >/dev/null && [ "$(id -u)" = 0 ] && ! { apt_has linux-image-amd64 && apt_has busybox-static; }; then
    log "apt has no candidate for linux-image-amd64 / busybox-static: apt-get update"
    apt-get update -qq >&2 || log "apt-get update failed; trying anyway"
fi

# The kernel: one extracted before wins (no network once cached), else the generic flavour that
# linux-image-amd64 depends on now (not -cloud-, not -rt-: those have no vcan), else the pinned one.
kernel_pkg=${THBIPC_VM_KERNEL_PKG:-}
if [ -z "$kernel_pkg" ]; then
    kernel_pkg=$(ls "$cache"/kernel/*/ok 2>/dev/null | sed 's|/ok$||; s|.*/||' | sort -V | tail -n 1 || true)
fi
if [ -z "$kernel_pkg" ]; then
    kernel_pkg=$(apt-cache depends linux-image-amd64 2>/dev/null |
        sed -n 's/^ *Depends: \(linux-image-[0-9][0-9.]*-[0-9]*-amd64\)$/\1/p' | head -n 1 || true)
    kernel_pkg=${kernel_pkg:-$PINNED_KERNEL_PKG}
fi
case $kernel_pkg in
    *-cloud-* | *-rt-*) no_vm "$kernel_pkg has no vcan; use the generic linux-image-<ver>-amd64" ;;
esac

# Kernel image and the four CAN modules, decompressed (busybox insmod reads plain .ko only).
kdir=$cache/kernel/$kernel_pkg
if [ ! -f "$kdir/ok" ]; then
    kernel_deb=$(fetch_deb "$kernel_pkg") ||
        no_vm "cannot download the kernel package $kernel_pkg ($(tail -n 1 "$cache/debs/apt.err" 2>/dev/null); 'apt-get update' first?)"
    rm -rf "$kdir" && mkdir -p "$kdir/x" "$kdir/modules"
    dpkg-deb --fsys-tarfile "$kernel_deb" | tar -x -C "$kdir/x" --wildcards \
        './boot/vmlinuz-*' './lib/modules/*/kernel/net/can/can.ko*' './lib/modules/*/kernel/net/can/can-raw.ko*' \
        './lib/modules/*/kernel/drivers/net/can/dev/can-dev.ko*' './lib/modules/*/kernel/drivers/net/can/vcan.ko*' ||
        no_vm "$kernel_deb does not contain vmlinuz and can.ko can-raw.ko can-dev.ko vcan.ko"
    cp "$kdir"/x/boot/vmlinuz-* "$kdir/vmlinuz"
    for m in can can-raw can-dev vcan; do
        f=$(find "$kdir/x/lib/modules" -name "$m.ko*" | head -n 1 || true)
        [ -n "$f" ] || no_vm "$kernel_deb has no $m.ko"
        case $f in
            *.ko) cp "$f" "$kdir/modules/$m.ko" ;;
            *.ko.xz) xz -dc "$f" >"$kdir/modules/$m.ko" ;;
            *.ko.zst) zstd -qdc "$f" >"$kdir/modules/$m.ko" ;;
            *.ko.gz) gzip -dc "$f" >"$kdir/modules/$m.ko" ;;
            *) no_vm "unknown module compression: $f" ;;
        esac
    done
    rm -rf "$kdir/x"
    extract_vmlinux "$kdir/vmlinuz" "$kdir/vmlinux" || rm -f "$kdir/vmlinux"
    basename "$kernel_deb" >"$kdir/ok"
    rm -f "$kernel_deb" # 70 MB, and everything needed from it is extracted
fi
# The uncompressed kernel boots through its PVH entry, skipping ~5 s of emulated decompression.
kernel_image=$kdir/vmlinuz
[ -s "$kdir/vmlinux" ] && [ "${THBIPC_VM_BZIMAGE:-0}" != 1 ] && kernel_image=$kdir/vmlinux
busybox_deb=$(fetch_deb busybox-static) ||
    no_vm "cannot download busybox-static ($(tail -n 1 "$cache/debs/apt.err" 2>/dev/null); 'apt-get update' first?)"
bbdir=$cache/busybox/$(basename "$busybox_deb" .deb)
if [ ! -x "$bbdir/busybox" ]; then
    rm -rf "$bbdir" && mkdir -p "$bbdir/x"
    dpkg-deb -x "$busybox_deb" "$bbdir/x"
    cp "$bbdir/x/bin/busybox" "$bbdir/busybox"
    rm -rf "$bbdir/x"
fi
busybox=$bbdir/busybox
flock -u 9
log "kernel $(cat "$kdir/ok") ($(basename "$kernel_image")), $(basename "$busybox_deb") ($(elapsed) s)"

# ---------------------------------------------------------------------------------------------------
# Static guest binaries.

mkdir -p "$work/bin"
if [ ! -x "$work/bin/can-probe" ] || [ "$here/can-probe.c" -nt "$work/bin/can-probe" ]; then
    ${CC:-cc} -static -O2 -Wall -o "$work/bin/can-probe" "$here/can-probe.c" ||
        build_failed "cc -static tests/vm/can-probe.c (needs gcc and libc6-dev)"
fi

guest_bins=("$work/bin/can-probe")
for f in ${THBIPC_VM_EXTRA_BINS:-}; do
    [ -x "$f" ] || { echo "run-vcan-e2e: THBIPC_VM_EXTRA_BINS: $f is not an executable" >&2; exit $EXIT_USAGE; }
    guest_bins+=("$f")
done
if [ $probe_only = 0 ]; then
    if [ -n "${THBIPC_VM_BIN_DIR:-}" ]; then
        bin_dir=$THBIPC_VM_BIN_DIR
    else
        log "building static thbipc and thbip-simctl into $work/cargo (crt-static, release)"
        # Its own target dir: the static flags must not invalidate the shared target/. Only the target
        # crates get +crt-static (explicit --target), so build scripts and proc macros stay dynamic.
        (
            cd "$repo"
            unset RUSTFLAGS CARGO_BUILD_RUSTFLAGS CARGO_TARGET_DIR CARGO_BUILD_TARGET
            CARGO_ENCODED_RUSTFLAGS=$'-Ctarget-feature=+crt-static' \
                CARGO_PROFILE_RELEASE_DEBUG=0 \
                "${CARGO:-cargo}" build --release --target "$target" --target-dir "$work/cargo" \
                -p thbipc --bin thbipc -p runtime --bin thbip-simctl
        ) || build_failed "cargo build of the static thbipc and thbip-simctl"
        bin_dir=$work/cargo/$target/release
    fi
    for b in thbipc thbip-simctl; do
        [ -x "$bin_dir/$b" ] || build_failed "$bin_dir/$b missing"
        file_out=$(file -b "$bin_dir/$b" 2>/dev/null || echo "static")
        case $file_out in
            *dynamically\ linked*) build_failed "$bin_dir/$b is dynamically linked (needs crt-static)" ;;
        esac
        guest_bins+=("$bin_dir/$b")
    done
fi

# ---------------------------------------------------------------------------------------------------
# Initramfs: busybox, modules, /init, /vm/{env,scenario.sh,bin/*,bundle.thb}.

root=$work/initramfs
rm -rf "$root"
mkdir -p "$root"/{bin,dev,proc,sys,tmp,out,lib/modules,vm/bin}
cp "$busybox" "$root/bin/busybox"
cp "$kdir"/modules/*.ko "$root/lib/modules/"
cp "$here/init" "$root/init"
chmod 755 "$root/init"
cp "${guest_bins[@]}" "$root/vm/bin/"
if [ $probe_only = 1 ] && [ -z "$scenario" ]; then
    printf 'echo "probe-only: vcan0 works"\nexit 0\n' >"$root/vm/scenario.sh"
else
    scenario=${scenario:-$here/scenario-thbipc.sh}
    [ -f "$scenario" ] || { echo "run-vcan-e2e: no scenario $scenario" >&2; exit $EXIT_USAGE; }
    cp "$scenario" "$root/vm/scenario.sh"
fi
# A mission through the whole pipeline: compiled here by the static thbipc, played in the `walk` case.
walk=${THBIPC_VM_WALK-examples/straight_walk.walk}
[ $probe_only = 0 ] || walk=""
default_cases="nominal fault sigint"
if [ -n "$walk" ]; then
    log "thbipc build $walk -o $work/walk.thb"
    (cd "$repo" && "$bin_dir/thbipc" build "$walk" -o "$work/walk.thb") || {
        echo "run-vcan-e2e: FAILED: thbipc build $walk was refused (see above; THBIPC_VM_WALK= skips the walk case)" >&2
        exit $EXIT_FAIL
    }
    cp "$work/walk.thb" "$root/vm/walk.thb"
    default_cases="$default_cases walk"
fi
if [ -n "${THBIPC_VM_BUNDLE:-}" ]; then
    [ -f "$THBIPC_VM_BUNDLE" ] || { echo "run-vcan-e2e: THBIPC_VM_BUNDLE=$THBIPC_VM_BUNDLE: no such file" >&2; exit $EXIT_USAGE; }
    cp "$THBIPC_VM_BUNDLE" "$root/vm/bundle.thb"
fi
# What the fault case's controlled stop must say: for lost-feedback of joint J, the runtime reports
# "feedback lost: no feedback from MC<n>" with n = J's can_node in the robot description; this pins
# the stop to the injected fault rather than to, say, emulation jitter on another node.
fault_inject=${THBIPC_VM_FAULT_INJECT:-lost-feedback:l_knee@1.0}
fault_expectation() {
    local spec=$1 joint node
    case $spec in
        lost-feedback:*)
            joint=${spec#lost-feedback:}
            joint=${joint%%@*}
            node=$(awk -v j="$joint" '
                /^\[\[joint\]\]/ { name = "" }
                /^name *=/ { v = $0; sub(/^name *= *"/, "", v); sub(/".*/, "", v); name = v }
                /^can_node *=/ && name == j { v = $0; sub(/^can_node *= */, "", v); sub(/[^0-9].*/, "", v); print v; exit }
            ' "$repo/stdlib/robots/thbip2/thbip2.toml" 2>/dev/null)
            if [ -n "$node" ]; then echo "feedback lost: no feedback from MC$node "; else echo "feedback lost"; fi
            ;;
        *) echo "FAULT" ;;
    esac
}
{
    printf 'VM_IFACE=vcan0\n'
    printf 'VM_SCENARIO_TIMEOUT=%q\n' "$scenario_timeout"
    printf 'VM_RUN_ARGS=%q\n' "${THBIPC_VM_RUN_ARGS-$default_run_args}"
    printf 'VM_SIM_ARGS=%q\n' "${THBIPC_VM_SIM_ARGS-$default_sim_args}"
    printf 'VM_CASES=%q\n' "${THBIPC_VM_CASES:-$default_cases}"
    printf 'VM_FAULT_INJECT=%q\n' "$fault_inject"
    printf 'VM_FAULT_EXPECT=%q\n' "${THBIPC_VM_FAULT_EXPECT:-$(fault_expectation "$fault_inject")}"
    printf 'VM_WARMUP=%q\n' "${THBIPC_VM_WARMUP:-$default_warmup}"
    printf 'VM_SIGINT_AFTER=%q\n' "${THBIPC_VM_SIGINT_AFTER:-}"
} >"$root/vm/env"
initrd=$work/initramfs.cpio
(cd "$root" && find . | sort | "$busybox" cpio -o -H newc -R 0:0 >"$initrd" 2>/dev/null)
log "initramfs $(($(stat -c %s "$initrd") / 1024)) KiB, guest clock $clock ($(elapsed) s)"

# ---------------------------------------------------------------------------------------------------
# Boot. Console on ttyS0 -> console.log; /out comes back base64 on ttyS1 -> out.b64.

out=$work/out
rm -rf "$out"
mkdir -p "$out"
console=$out/console.log
: >"$console"
kernel_args=${THBIPC_VM_APPEND-}
t_boot=$(date +%s.%N)
# Wall-clock time to /init (guest uptime is virtual under icount): a watcher polls the console file.
(
    while ! grep -qa 'VM-INIT: started' "$console" 2>/dev/null; do sleep 0.2; done
    date +%s.%N >"$out/init.wall"
) &
watcher=$!
set +e
timeout -k 5 "$timeout_s" "$qemu" \
    -accel tcg -smp "$smp" -m "$mem" $clock_args ${THBIPC_VM_QEMU_ARGS:-} \
    -nodefaults -no-user-config -display none -no-reboot \
    -kernel "$kernel_image" -initrd "$initrd" \
    -append "console=ttyS0 quiet loglevel=4 panic=-1 rdinit=/init ${kernel_args}" \
    -serial "file:$console" -serial "file:$out/out.b64" \
    </dev/null >"$out/qemu.txt" 2>&1
qemu_rc=$?
set -e
kill "$watcher" 2>/dev/null || true
wait "$watcher" 2>/dev/null || true
init_wall=$( [ -s "$out/init.wall" ] && awk -v a="$t_boot" -v b="$(cat "$out/init.wall")" 'BEGIN { printf "%.1f", b - a }' || echo "?")
vm_s=$(awk -v a="$t_boot" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')

# One cleaned copy (no CR, no terminal escapes) for printing and parsing; files, not pipes into
# `head`, so that pipefail never sees a SIGPIPE.
text=$out/console.txt
tr -d '\r' <"$console" | sed 's/\x1b\[[0-9;?]*[a-zA-Z]//g' >"$text"
echo "----- VM console ($console) -----"
sed 's/^/vm| /' "$text"
echo "----- end of VM console -----"

if [ -s "$out/out.b64" ]; then
    mkdir -p "$out/files"
    tr -d '\r' <"$out/out.b64" | sed -n '/^VM-OUT-BEGIN$/,/^VM-OUT-END$/p' | sed '1d;$d' |
        base64 -d 2>/dev/null | tar -xz -C "$out/files" 2>/dev/null &&
        log "guest /out copied to $out/files"
fi

marker() { sed -n "/^$1/{s/^$1 *//p;q;}" "$text"; }
started=$(marker 'VM-INIT: started')
if [ -z "$started" ]; then
    qemu_msg=$(tail -n 3 "$out/qemu.txt" 2>/dev/null | tr '\n' ' ')
    if [ $qemu_rc = 124 ]; then
        no_vm "the kernel did not reach /init within ${timeout_s} s (qemu: ${qemu_msg:-no message})"
    fi
    no_vm "the kernel did not reach /init; qemu exited $qemu_rc ${qemu_msg:+($qemu_msg)}"
fi
vm_error=$(marker 'VM-INIT-ERROR:')
[ -z "$vm_error" ] || no_vm "inside the VM: $vm_error"
result=$(marker 'VM-RESULT:')
boot_s=$(echo "$started" | sed -n 's/.*uptime=\([0-9.]*\).*/\1/p')
ready_s=$(marker 'VM-CAN-READY' | sed -n 's/.*uptime=\([0-9.]*\).*/\1/p')
log "timing: qemu start to /init ${init_wall} s wall (guest uptime ${boot_s:-?} s, vcan0 ready at ${ready_s:-?} s, $clock clock), VM wall ${vm_s} s, total $(elapsed) s"

if [ -z "$result" ]; then
    echo "run-vcan-e2e: FAILED: the VM gave no result within ${timeout_s} s (qemu exit $qemu_rc): the scenario hung?" >&2
    exit $EXIT_FAIL
fi
code=${result%% *}
sed -n 's/^CASE /run-vcan-e2e: CASE /p' "$text"
if [ "$code" = 0 ]; then
    log "PASSED (SocketCAN end to end on vcan0 in the VM)"
    exit 0
fi
[ "$code" = 124 ] && echo "run-vcan-e2e: FAILED: the scenario timed out inside the VM" >&2
echo "run-vcan-e2e: FAILED: scenario exit status $code" >&2
exit $EXIT_FAIL
