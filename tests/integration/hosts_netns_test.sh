#!/bin/bash
# One team over three hosts, simulated with network namespaces (README "Several hosts").
#
# Three namespaces a, b, c (the hosts) hang on a bridge in a fourth one (the switch) through veth
# pairs, with private addresses 10.213.K.1-3/24 that exist only inside them and tc netem delay
# on every host's link. Each host runs `coopctl host`; one `coopctl launch` in host a runs
# paper_sim2 in lockstep split over the three (a: recorder, mission, simulator, discovery server
# 0; b: localizer, controller, weighting, discovery server 1; c: UAV and UGV agents). Mid-run,
# discovery server 0 is killed with SIGKILL (the launch restarts it) and then server 1 is frozen
# (SIGSTOP) while a new participant on host c must discover the team: through the restarted
# server 0 alone. Asserts: the run completes and paper_sim2's results hold (summary.json, as
# team_test asserts them), every host kept its own logs, the links carried the traffic, no
# interface other than the namespaces' own exists in them, and a launcher killed with SIGKILL
# makes the daemons stop its processes. Needs root; exits 77 (skip) otherwise.
# usage: hosts_netns_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
BUILD=$1
SRC=$2
if [ "$(id -u)" != 0 ]; then
  echo "SKIP: hosts_netns needs root (ip netns, veth, tc); run the tests as root"
  exit 77
fi
for tool in ip tc unshare jq fast-discovery-server; do
  command -v "$tool" >/dev/null || { echo "SKIP: $tool not found"; exit 77; }
done
# Everything this test does happens in a private network namespace of its own (only lo) and in
# the named namespaces it creates: no command can reach this machine's real interfaces.
if [ "${COOP_HOSTS_INSIDE:-}" != 1 ]; then
  COOP_HOSTS_INSIDE=1 exec unshare -n "$0" "$@"
fi
ip link set lo up

CTL=$BUILD/agents/coopctl/coopctl
[ -x "$CTL" ] || { echo "FAIL: $CTL not built"; exit 1; }
TAG=coop_$$
K=$((100 + $$ % 150))
NET=10.213.$K
DOMAIN=$((150 + $$ % 50))
WORK=$(mktemp -d /tmp/coop-hosts-XXXXXX)
HOSTS=(a b c)
NETEM=
declare -A ADDR=([a]=$NET.1 [b]=$NET.2 [c]=$NET.3)
SERVERS="$NET.1:11811;$NET.2:11811"
PIDS=()
T0=$(date +%s.%N)
since() { awk -v a="$(date +%s.%N)" -v b="$1" 'BEGIN { printf "%.2f", a - b }'; }
elapsed() { since "$T0"; }

cleanup() {
  local rc=$?
  set +e
  for pid in "${PIDS[@]}"; do kill -TERM "$pid" 2>/dev/null; done
  sleep 0.5
  for ns in "${HOSTS[@]}" br; do
    # Whatever is still running in our namespaces is ours: stop it by pid, then drop the ns.
    for pid in $(ip netns pids "${TAG}_$ns" 2>/dev/null); do kill -KILL "$pid" 2>/dev/null; done
    ip netns del "${TAG}_$ns" 2>/dev/null
  done
  if [ $rc -ne 0 ]; then
    for f in "$WORK"/*.log; do echo "---- $f (tail)"; tail -n 25 "$f"; done
    echo "work folder kept: $WORK"
  else
    rm -rf "$WORK"
  fi
  exit $rc
}
trap cleanup EXIT
trap 'exit 1' INT TERM

fail() { echo "FAIL: $*"; exit 1; }
in_ns() { local ns=$1; shift; ip netns exec "${TAG}_$ns" "$@"; }

# ---------------------------------------------------------------- the three hosts and a switch
ip netns add "${TAG}_br"
ip -n "${TAG}_br" link add br0 type bridge
ip -n "${TAG}_br" link set br0 up
ip -n "${TAG}_br" link set lo up
for h in "${HOSTS[@]}"; do
  ns=${TAG}_$h
  ip netns add "$ns"
  # Both ends are created inside our namespaces: nothing is ever added to another one.
  ip -n "${TAG}_br" link add "v$h" type veth peer name eth0 netns "$ns"
  for n in "${TAG}_br" "$ns"; do
    ip netns exec "$n" sysctl -qw net.ipv6.conf.all.disable_ipv6=1
    ip netns exec "$n" sysctl -qw net.ipv6.conf.default.disable_ipv6=1
  done
  ip -n "${TAG}_br" link set "v$h" master br0
  ip -n "${TAG}_br" link set "v$h" up
  ip -n "$ns" link set lo up
  ip -n "$ns" addr add "${ADDR[$h]}/24" dev eth0
  ip -n "$ns" link set eth0 up
  # A wide-area-ish link: 1 ms each way (every packet leaving a host), a little jitter; when
  # the kernel has netem (sch_netem).
  if ip netns exec "$ns" tc qdisc add dev eth0 root netem delay 1ms 200us 2>/dev/null; then
    NETEM="1 ms +- 0.2 ms on every link"
  else
    NETEM="none (this kernel has no netem qdisc)"
  fi
done
echo "hosts a, b, c on $NET.0/24; link delay: $NETEM"
# Wait for every link to carry (a participant created on a link without carrier may never use it).
for h in "${HOSTS[@]}"; do
  for _ in $(seq 50); do
    [ "$(in_ns "$h" cat /sys/class/net/eth0/operstate)" = up ] && break
    sleep 0.1
  done
  [ "$(in_ns "$h" cat /sys/class/net/eth0/operstate)" = up ] || fail "host $h's link is not up"
done
sleep 1

# Each namespace has only lo and its own link (the switch: its bridge and the three veths), and
# every veth's other end is in one of our namespaces.
for h in "${HOSTS[@]}"; do
  links=$(ip -n "${TAG}_$h" -o link show | awk -F': ' '{print $2}' | cut -d@ -f1 | sort | xargs)
  [ "$links" = "eth0 lo" ] || fail "host $h has interfaces '$links' (expected eth0 lo)"
done
links=$(ip -n "${TAG}_br" -o link show | awk -F': ' '{print $2}' | cut -d@ -f1 | sort | xargs)
[ "$links" = "br0 lo va vb vc" ] || fail "the switch has interfaces '$links'"
for h in "${HOSTS[@]}"; do
  ip -n "${TAG}_br" -d link show "v$h" | grep -q "link-netns ${TAG}_$h" ||
    fail "veth v$h's peer is not in ${TAG}_$h"
done

rx_tx() {  # host -> "rx_bytes tx_bytes" of its eth0 (/proc/net/dev is per namespace)
  in_ns "$1" sed 's/^ *//' /proc/net/dev | awk -F'[: ]+' '$1 == "eth0" { print $2, $10 }'
}

# ---------------------------------------------------------------- one coopctl host per host
for h in "${HOSTS[@]}"; do
  mkdir -p "$WORK/$h"
  # (ip netns exec execs the command: $! is the daemon's pid)
  ip netns exec "${TAG}_$h" "$CTL" host --name "$h" --domain "$DOMAIN" --interface "${ADDR[$h]}" \
    --discovery-servers "$SERVERS" --out "$WORK/$h" >"$WORK/host_$h.log" 2>&1 &
  PIDS+=($!)
done

# paper_sim2 with hosts and a placement (fields 22-23).
SCN=$WORK/paper_sim2_hosts.txtpb
grep -v '^qos_profile' "$SRC/../../launch_scripts/scenarios/paper_sim2.txtpb" >"$SCN"
cat >>"$SCN" <<EOF
hosts { name: "a" address: "${ADDR[a]}" discovery_server_port: 11811 }
hosts { name: "b" address: "${ADDR[b]}" discovery_server_port: 11811 }
hosts { name: "c" address: "${ADDR[c]}" }
placement { process: "localizer" host: "b" }
placement { process: "controller" host: "b" }
placement { process: "weighting" host: "b" }
placement { process: "uav" host: "c" }
placement { process: "ugv_*" host: "c" }
EOF

# `coopctl plan` shows the placement; a placement naming an unknown host is refused.
in_ns a "$CTL" plan "$SCN" --domain "$DOMAIN" >"$WORK/plan.log"
grep -q "c $NET.3: ugv_1 ugv_2 ugv_3 ugv_4 uav" "$WORK/plan.log" ||
  grep -q "c $NET.3: uav ugv_1 ugv_2 ugv_3 ugv_4" "$WORK/plan.log" ||
  fail "coopctl plan does not show host c's processes: $(cat "$WORK/plan.log")"
sed 's/host: "c"/host: "d"/' "$SCN" >"$WORK/bad.txtpb"
if in_ns a "$CTL" plan "$WORK/bad.txtpb" >"$WORK/bad.log" 2>&1; then
  fail "a placement on an unknown host was accepted"
fi
grep -q "placement\[3\].host: unknown host 'd' (hosts: a, b, c)" "$WORK/bad.log" ||
  fail "unexpected message for an unknown host: $(cat "$WORK/bad.log")"

before_a=$(rx_tx a)
outer_lo() {  # TX packets of lo in this test's own namespace (where no team process may run)
  sed 's/^ *//' /proc/net/dev | awk -F'[: ]+' '$1 == "lo" { print $11 }'
}
outer_before=$(outer_lo)
# ---------------------------------------------------------------- the run, split over a, b, c
RUN=$WORK/run
ip netns exec "${TAG}_a" "$CTL" launch "$SCN" --domain "$DOMAIN" --out "$RUN" --duration 40 \
  >"$WORK/launch.log" 2>&1 &
LAUNCH=$!
PIDS+=($LAUNCH)

wait_sim_time() {  # sim time the status line in launch log $3 must reach, timeout s
  local want=$1 timeout=$2 log=$3 t
  for _ in $(seq $((timeout * 10))); do
    t=$(grep -o '^\[coopctl\] t *[0-9.]*' "$log" 2>/dev/null | tail -n 1 |
        awk '{print $3}')
    if [ -n "$t" ] && awk -v t="$t" -v w="$want" 'BEGIN { exit !(t >= w) }'; then return 0; fi
    kill -0 "$LAUNCH" 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}
server_pid() {  # host id -> pid of discovery server <id> in that host's namespace
  local h=$1 id=$2 pid
  for pid in $(ip netns pids "${TAG}_$h"); do
    if tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | grep -q "fast-discovery-server -i $id "; then
      echo "$pid"
      return 0
    fi
  done
  return 1
}

wait_sim_time 6 45 "$WORK/launch.log" || fail "the distributed team never reached sim t = 6 s"
echo "[$(elapsed) s] team running over 3 hosts; killing discovery server 0 (SIGKILL)"
pid0=$(server_pid a 0) || fail "no discovery server 0 on host a"
kill -KILL "$pid0"
for _ in $(seq 100); do  # restarted 4 s after its death (a lease + 1 s)
  new0=$(server_pid a 0 || true)
  [ -n "$new0" ] && [ "$new0" != "$pid0" ] && break
  sleep 0.1
done
[ -n "${new0:-}" ] && [ "$new0" != "$pid0" ] || fail "discovery server 0 was not restarted"
echo "[$(elapsed) s] discovery server 0 back as pid $new0; freezing server 1 (SIGSTOP)"
sleep 2  # the clients announce themselves to the new server (1 s period)
pid1=$(server_pid b 1) || fail "no discovery server 1 on host b"
kill -STOP "$pid1"
# A participant that joins now (on host c) can only learn of the team from the restarted server.
t_join=$(date +%s.%N)
if ! in_ns c env COOP_DISCOVERY_SERVERS="$SERVERS" COOP_INTERFACE="${ADDR[c]}" \
  timeout 15 "$CTL" topic echo coop/sim/clock --domain "$DOMAIN" --profile coop_hosts \
  --count 1 >"$WORK/late_joiner.log" 2>&1; then
  kill -CONT "$pid1"
  # Diagnosis: does it find the team with both servers up?
  in_ns c env COOP_DISCOVERY_SERVERS="$SERVERS" COOP_INTERFACE="${ADDR[c]}" \
    timeout 10 "$CTL" topic echo coop/sim/clock --domain "$DOMAIN" --profile coop_hosts \
    --count 1 >"$WORK/late_joiner_both.log" 2>&1 &&
    echo "(with server 1 running again, a new participant does find the team)"
  fail "a new participant found no team through the restarted discovery server 0"
fi
join_s=$(since "$t_join")
kill -CONT "$pid1"
grep -q "sim_time_s" "$WORK/late_joiner.log" || fail "the late joiner printed no sample"
printf '[%s s] late joiner on host c got a sample %.2f s after it started (server 1 frozen)\n' \
  "$(elapsed)" "$join_s"

set +e
wait "$LAUNCH"
rc=$?
set -e
[ $rc -eq 0 ] || fail "coopctl launch exited with $rc"
echo "[$(elapsed) s] run finished"
grep -q "discovery_0 exited with 137" "$WORK/launch.log" ||
  fail "the launch did not report the discovery server's death"

# ---------------------------------------------------------------- paper_sim2's results
SUM=$RUN/report/summary.json
[ -f "$SUM" ] || fail "no $SUM"
jq . "$SUM" >"$WORK/summary.log"
num() { jq -r "$1 // 0" "$SUM"; }
e0=$(num .ep_norm_initial)
e1=$(num .ep_norm_final)
oa_n=$(jq '.oa_windows | length' "$SUM")
oa_start=$(num '.oa_windows[0].start_s')
oa_end=$(num '.oa_windows[0].end_s')
ep_oa=$(num .ep_norm_max_during_oa)
rec=$(num .es_recovery_time_s)
clear=$(num .min_obstacle_clearance_m)
printf 'paper_sim2 over 3 hosts: |e_p| %.3g -> %.3g, OA window %.2f..%.2f s (%s), max |e_p| in OA %.3g, e_s recovery %.2f s, min clearance %.3f m\n' \
  "$e0" "$e1" "$oa_start" "$oa_end" "$oa_n" "$ep_oa" "$rec" "$clear"
check() { awk "BEGIN { exit !($1) }" || fail "$2 ($1)"; }
check "$e0 > 0.204 && $e0 < 0.224" "initial |e_p| of sim 2 is 0.214"
check "$e1 < 0.01 * $e0" "|e_p| decays to near zero"
check "$oa_n >= 1" "an obstacle-avoidance window happens"
check "$oa_start > 11.1 && $oa_start < 15.1" "the window starts within 2 s of the paper's 13.1 s"
check "$oa_end > 27.3 && $oa_end < 33.3" "the window ends within 3 s of the paper's 30.3 s"
check "$ep_oa < 0.05 * $e0" "|e_p| stays under 5 % of its initial value during avoidance"
check "$rec > 0 && $rec < 10" "|e_s| recovers within 10 s after the window"
check "$clear > 0" "no contact with the obstacle"

# Discovery across hosts: from the simulator waiting for its agents to all of them announced.
sim_log=$RUN/logs/sim.log
ts() { grep -m1 "$1" "$sim_log" | sed -E 's/^\[[0-9-]* ?([0-9:.]*)\].*/\1/'; }
t_wait=$(ts "waiting for .* agent(s) to announce")
t_all=$(ts "every agent is here")
if [ -n "$t_wait" ] && [ -n "$t_all" ]; then
  disc=$(awk -v a="$t_wait" -v b="$t_all" 'function s(t, p) { split(t, p, ":"); return p[1] * 3600 + p[2] * 60 + p[3] }
    BEGIN { printf "%.2f", s(b) - s(a) }')
  echo "lockstep agents on 3 hosts all announced ${disc} s after the simulator started waiting"
fi

# Logs stay on each host.
run_name=$(basename "$RUN")
for f in a:sim a:recorder a:mission b:localizer b:controller b:weighting b:discovery_1 c:uav c:ugv_3; do
  h=${f%%:*}
  p=${f#*:}
  if [ "$h" = a ]; then log=$RUN/logs/$p.log; else log=$WORK/$h/$run_name/logs/$p.log; fi
  [ -s "$log" ] || fail "no log of $p on host $h ($log)"
done
[ ! -e "$RUN/logs/ugv_3.log" ] || fail "ugv_3 logged on host a, not on its own host"

# The links carried the team's traffic (not shared memory behind their back).
read -r rx0 tx0 <<<"$before_a"
read -r rx1 tx1 <<<"$(rx_tx a)"
mb=$(awk -v a="$rx0" -v b="$tx0" -v c="$rx1" -v d="$tx1" 'BEGIN { print (c - a + d - b) / 1e6 }')
printf "host a's link carried %.1f MB during the run\n" "$mb"
check "$mb > 2" "the hosts talked over their links"
[ "$(ip -o link show | awk -F': ' '{print $2}' | xargs)" = lo ] ||
  fail "the test's own namespace has interfaces other than lo"
[ "$(outer_lo)" = "$outer_before" ] ||
  fail "traffic outside the host namespaces ($(($(outer_lo) - outer_before)) packets on lo)"

# After the launch, the daemons run nothing but themselves.
sleep 0.5
for h in b c; do
  n=$(ip netns pids "${TAG}_$h" | wc -l)
  [ "$n" -eq 1 ] || fail "host $h still runs $((n - 1)) process(es) after the launch ended"
done

# ---------------------------------------------------------------- a launcher killed with -9
ip netns exec "${TAG}_a" "$CTL" launch "$SCN" --domain "$DOMAIN" --out "$WORK/run_killed" \
  --duration 600 \
  >"$WORK/launch_killed.log" 2>&1 &
LAUNCH=$!
PIDS+=($LAUNCH)
wait_sim_time 1 30 "$WORK/launch_killed.log" || fail "the second launch never ran"
[ "$(ip netns pids "${TAG}_c" | wc -l)" -ge 6 ] || fail "host c does not run its 5 processes"
# A fault for a remote process goes through its host's daemon (coopctl kill -> launch -> host c).
proc_pid() {  # host process-name -> pid
  local pid
  for pid in $(ip netns pids "${TAG}_$1"); do
    if tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | grep -q -- "--name $2 "; then
      echo "$pid"
      return 0
    fi
  done
  return 1
}
ugv_before=$(proc_pid c ugv_3) || fail "no ugv_3 on host c"
in_ns a env COOP_DISCOVERY_SERVERS="$SERVERS" COOP_INTERFACE="${ADDR[a]}" \
  "$CTL" kill ugv_3 --restart-after 0.5 --domain "$DOMAIN" --profile coop_hosts \
  >"$WORK/kill.log" 2>&1 || fail "coopctl kill ugv_3 failed: $(cat "$WORK/kill.log")"
grep -q "^fault ugv_3 .*SIGKILL to pid $ugv_before.*on host c" "$WORK/kill.log" ||
  fail "unexpected answer to coopctl kill: $(cat "$WORK/kill.log")"
for _ in $(seq 50); do
  ugv_after=$(proc_pid c ugv_3 || true)
  [ -n "$ugv_after" ] && [ "$ugv_after" != "$ugv_before" ] && break
  sleep 0.1
done
[ -n "$ugv_after" ] && [ "$ugv_after" != "$ugv_before" ] || fail "ugv_3 was not restarted on host c"
echo "[$(elapsed) s] coopctl kill ugv_3: killed on host c (pid $ugv_before), back as pid $ugv_after"
kill -KILL "$LAUNCH"
t_kill=$(date +%s.%N)
for _ in $(seq 100); do
  [ "$(ip netns pids "${TAG}_c" | wc -l)" -eq 1 ] && [ "$(ip netns pids "${TAG}_b" | wc -l)" -eq 1 ] &&
    break
  sleep 0.1
done
stop_s=$(since "$t_kill")
[ "$(ip netns pids "${TAG}_c" | wc -l)" -eq 1 ] || fail "host c kept the killed launch's processes"
[ "$(ip netns pids "${TAG}_b" | wc -l)" -eq 1 ] || fail "host b kept the killed launch's processes"
grep -q "liveliness was lost\|launcher is gone" "$WORK/host_c.log" ||
  fail "host c does not say why it stopped the launch"
printf '[%s s] launcher killed: hosts b and c stopped its processes %.2f s later (%s)\n' \
  "$(elapsed)" "$stop_s" "$(grep -o 'stopping, .*' "$WORK/host_c.log" | tail -n 1)"
echo "PASS: paper_sim2 over 3 hosts (discovery server restart survived), logs per host, traffic on the links only, orphaned processes stopped"
