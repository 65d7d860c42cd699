/// @file
/// What Fast DDS 2.9 leaves in /dev/shm when a process dies without closing its shared-memory
/// transport (kill -9), and how coop keeps the participant ids of a domain from running out over
/// hundreds of kills.
///
/// A participant owns one segment (`fastrtps_<16 hex digits>`, ~550 kB with coop's profiles, its
/// lock `_el`) and two ports (`fastrtps_port<P>`, ~52 kB each, lock `_el`, mutex
/// `sem.fastrtps_port<P>_mutex`), P being fixed by its participant id (claim_participant_id).
///  - A dead owner's segment is removed by the last peer that drops it (Fast DDS counts its
///    users), or by `fastdds shm clean` (coopctl launch runs it when it ends, and only when no
///    other process maps Fast DDS shared memory: clean_dead_shm_when_alone). coop removes none
///    while a team runs: a peer may still hold unread buffers of it in its port queue.
///  - Port files stay after their owner's death (and after a clean exit while a peer held them
///    open). claim_participant_id() used to skip every id whose port files exist, so 120 kills
///    exhausted a domain. It now reuses the ids of dead owners, least recently used first, with
///    their port files: the next owner opens the existing port, finds its listener dead and
///    regenerates it, and the peers, which keep a port open for their whole life, follow. A port
///    file deleted and created anew is one those peers' samples never reach (measured: every
///    restart after the 120th unreachable, shm_kill_campaign), so coop never deletes them either.
///  - A dead owner's port may still queue descriptors of buffers that were never read. When such
///    a buffer's segment is gone (its writer exited, and the dead reader never opened it), Fast
///    DDS 2.9's listener on the reused port fails on that descriptor without popping it, forever:
///    the new owner receives nothing over shared memory and logs "Error receiving data: No such
///    file or directory" in a tight loop (seen in the test suite: 1.1 million lines in 30 s). So
///    claim_participant_id() prefers the ids whose dead ports no live process maps, and removes
///    those port files before Fast DDS opens them: a fresh port has an empty queue. A port that a
///    live peer still maps is reused as before (deleting it would cut that peer off), last. If
///    one of those is stuck all the same, the agent stops with exit code 75 at the first such
///    line (set_shm_wedge_handler), so that a restart gets it a fresh id.
/// Port files are therefore bounded by the ids (2 per id, 120 ids per domain; 63 on domain 232,
/// whose higher ids' ports would pass 65535).
/// COOP_SHM_RECLAIM=0 restores the old rule (skip every id whose port files exist): for
/// measurements of the unreclaimed behaviour.
#pragma once

#include <cstdint>
#include <set>
#include <string>

namespace coop::dds {

/// Files and bytes.
struct ShmUsage {
  std::uint64_t files = 0;
  std::uint64_t bytes = 0;
};

/// Every regular file of `dir` (any owner), for measurements.
ShmUsage shm_usage(const std::string& dir);

/// False when COOP_SHM_RECLAIM is "0".
bool shm_reclaim_enabled();

/// The numbers P of the `<shm_dir>/fastrtps_port<P>` files that a live process maps: one pass
/// over /proc/<pid>/maps of the processes that may write to them (this user's; every process's
/// as root).
std::set<int> mapped_shm_ports(const std::string& shm_dir);

/// The live processes other than this one that map a Fast DDS shared-memory file of `shm_dir`
/// (a `fastrtps_*` segment or port): every running Fast DDS participant on this machine, any
/// domain (this user's; every process's as root).
std::set<int> fastdds_shm_users(const std::string& shm_dir);

/// Runs `fastdds shm clean` (removes the segments and ports whose owner is dead) only when no
/// other process uses Fast DDS shared memory (fastdds_shm_users of /dev/shm is empty), and says
/// why not otherwise in `*why`. The tool removes every dead owner's segment on the machine, of
/// any domain: a live reader elsewhere that still queues a descriptor of such a segment (its
/// writer was killed a moment ago) would then fail on it forever (Fast DDS 2.9, above), so the
/// end of one team must not clean up under another. Returns whether it ran.
bool clean_dead_shm_when_alone(std::string* why);

/// Removes port `port`'s files from `shm_dir`: `fastrtps_port<P>`, its `_el` lock and its
/// `sem.fastrtps_port<P>_mutex`. Returns how many existed.
int remove_shm_port(const std::string& shm_dir, int port);

/// True if no live process holds the `_el` lock of `<shm_dir>/fastrtps_port<port>` (its owner
/// is dead or closed it), or the port does not exist.
bool shm_port_free(const std::string& shm_dir, int port);

}  // namespace coop::dds
