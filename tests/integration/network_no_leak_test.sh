#!/bin/bash
# Proves the network rule: with the default profile (coop_local), two coop processes discover
# each other and exchange samples while a veth interface - addressed and routed like a real
# NIC, default route and multicast included - transmits nothing. As a negative control, the same
# pair on Fast DDS's builtin transports does transmit on it, so the counter really measures.
# Everything happens in a private network namespace (unshare -n); the veth pair's both ends are
# in it, so no packet can leave. Needs root; exits 77 (skip) otherwise.
# usage: network_no_leak_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
BUILD=$1
SRC=$2
if [ "${COOP_NETNS_INSIDE:-}" != 1 ]; then
  if [ "$(id -u)" != 0 ]; then
    echo "SKIP: network_no_leak needs root (unshare -n, veth); run the tests as root"
    exit 77
  fi
  for tool in unshare ip; do
    command -v "$tool" >/dev/null || { echo "SKIP: $tool not found"; exit 77; }
  done
  COOP_NETNS_INSIDE=1 exec unshare -n "$0" "$@"
fi

HB=$BUILD/agents/heartbeat/coop_heartbeat
MON=$BUILD/agents/monitor/coop_monitor
ip link set lo up
ip link add coopv0 type veth peer name coopv1
# No IPv6 on the pair: the kernel's own neighbour discovery would otherwise move the counter.
for dev in coopv0 coopv1; do
  sysctl -qw net.ipv6.conf.$dev.disable_ipv6=1 2>/dev/null || true
done
ip addr add 10.213.7.1/24 dev coopv0
ip addr add 10.213.7.2/24 dev coopv1
ip link set coopv0 up
ip link set coopv1 up
ip route add default via 10.213.7.2 dev coopv0
ip route add 224.0.0.0/4 dev coopv0 2>/dev/null || true
sleep 0.3

# TX packets of coopv0, the same counter `ip -s link` prints (/proc/net/dev is per namespace;
# /sys would still show the host's interfaces after unshare -n).
tx() {
  local n
  n=$(sed 's/^ *//' /proc/net/dev | awk -F'[: ]+' '$1 == "coopv0" { print $11 }')
  [[ "$n" =~ ^[0-9]+$ ]] || { echo "FAIL: cannot read the coopv0 TX counter" >&2; exit 1; }
  echo "$n"
}

run_pair() {  # profile profiles_file -> monitor exit code
  local profile=$1 file=$2 domain=$3
  "$HB" --domain "$domain" --profile "$profile" --profiles-file "$file" --name hb_leak \
    --rate 50 --log-level warn &
  local hb=$!
  set +e
  "$MON" --domain "$domain" --profile "$profile" --profiles-file "$file" --expect-agents 1 \
    --expect-samples 50 --timeout 15 --log-level warn
  local rc=$?
  set -e
  kill -TERM $hb 2>/dev/null || true
  wait $hb 2>/dev/null || true
  return $rc
}

echo "== default profile (coop_local): exchange with zero packets on coopv0"
ip -s link show coopv0
before=$(tx)
if ! run_pair coop_local "$SRC/../../core/dds/profiles/coop_profiles.xml" 7; then
  echo "FAIL: the two processes did not exchange samples with the default profile"
  exit 1
fi
after=$(tx)
ip -s link show coopv0
echo "coopv0 tx_packets: before=$before after=$after"
if [ "$after" != "$before" ]; then
  echo "FAIL: the default profile sent $((after - before)) packet(s) on a non-loopback interface"
  exit 1
fi

echo "== negative control (builtin transports): the counter must move"
before=$(tx)
run_pair leaky_builtin "$SRC/leaky_builtin_profiles.xml" 8 || true
after=$(tx)
echo "coopv0 tx_packets: before=$before after=$after"
if [ "$after" -le "$before" ]; then
  echo "FAIL: the negative control sent nothing, so the counter proves nothing"
  exit 1
fi
echo "PASS: coop_local exchanged samples and sent 0 packets on coopv0; builtin transports sent $((after - before))"
