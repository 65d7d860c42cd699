#!/bin/sh
# Runs a test command in a fresh network namespace that has only a loopback interface, when
# possible (root + unshare), so that no test traffic can reach a real interface even by mistake.
# Shared memory (/dev/shm) is still shared with the host. Set COOP_TEST_NO_NETNS=1 to skip.
if [ "$(id -u)" = 0 ] && [ -z "${COOP_TEST_NO_NETNS:-}" ] && command -v unshare >/dev/null 2>&1 \
   && command -v ip >/dev/null 2>&1; then
  exec unshare -n sh -c 'ip link set lo up && exec "$@"' sh "$@"
fi
exec "$@"
