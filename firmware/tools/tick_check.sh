#!/bin/sh
# The tick gate: run the tickbench image (APP=tickbench HIL=1) under QEMU with -icount shift=0,
# where every instruction takes 1 ns of virtual time, so the count is deterministic; print the
# 10 Hz control tick's instructions (max and mean over the bench's PROPOSED circle runs) and
# fail when the max exceeds the limit, as size_check.sh fails an image over its size limits.
# hal_cycles counts at 168 MHz there: instructions = counts / 0.168 (6 instructions per count).
# usage: tick_check.sh ELF TICK_LIMIT [QEMU]
set -eu
elf=$1 limit=$2 qemu=${3:-qemu-system-arm}
out=$(mktemp)
done_line=$(printf '^tickbench .*\r$') # complete: the app ends its line with \r\n
trap 'rm -f "$out"' EXIT
"$qemu" -M netduinoplus2 -nographic -monitor none -icount shift=0 -serial stdio -serial null \
    -kernel "$elf" < /dev/null > "$out" 2> /dev/null &
pid=$!
waited=0
while ! grep -q "$done_line" "$out" && [ "$waited" -lt 1200 ] && kill -0 "$pid" 2> /dev/null; do
    sleep 0.1
    waited=$((waited + 1))
done
kill "$pid" 2> /dev/null || true
wait "$pid" 2> /dev/null || true
line=$(grep -m1 "$done_line" "$out" | tr -d '\r' || true)
if [ -z "$line" ]; then
    echo "error: $elf printed no tickbench line under QEMU within 120 s" >&2
    exit 1
fi
echo "$line"
echo "$line" | tr ' ' '\n' | awk -F= -v limit="$limit" -v elf="$elf" '
    { v[$1] = $2 }
    END {
        if (v["cycles_hz"] != 168000000 || v["track_ticks"] != v["ticks"]) {
            printf "error: %s: not a PROPOSED run at the emulator clock (cycles_hz=%s track_ticks=%s of %s)\n", elf, v["cycles_hz"], v["track_ticks"], v["ticks"]
            exit 1
        }
        worst = v["cycles_max"] / 0.168; mean = v["cycles_mean"] / 0.168
        printf "%s\n  control tick: max %d, mean %d instructions over %d ticks (%.1f%% of the %d-instruction limit)\n", elf, worst, mean, v["ticks"], 100 * worst / limit, limit
        printf "TICK instructions_max=%d instructions_mean=%d tick_limit=%d\n", worst, mean, limit
        if (worst > limit) { printf "error: control tick %d instructions exceeds the %d-instruction limit\n", worst, limit; exit 1 }
    }'
