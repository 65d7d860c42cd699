<?xml version="1.0" encoding="UTF-8" ?>
<!--
  coop's Fast DDS 2.9 profiles. Participants are created by name with
  create_participant_with_profile / get_participant_qos_from_profile, never from a copy of
  PARTICIPANT_QOS_DEFAULT (that would bypass this file and multicast on every interface).

  Participant profiles (choose with - -profile NAME or COOP_PROFILE):
    coop_local       default: shared memory + UDPv4 on 127.0.0.1 only, builtin transports off
                     (unicast over shared memory, UDPv4 multicast for discovery)
    coop_udp_local   UDPv4 on 127.0.0.1 only (no shared memory), builtin transports off
    coop_shm_only    shared memory only
  Every one keeps all traffic on this machine.
    coop_hosts       a team over several hosts (README "Several hosts"): shared memory + UDPv4,
                     discovery CLIENT of the servers in $COOP_DISCOVERY_SERVERS; the code
                     (core/dds/src/participant.cpp) adds the servers and restricts UDPv4 to
                     127.0.0.1 plus this host's $COOP_INTERFACE. Here the whitelist is
                     127.0.0.1 only, so the profile alone never leaves the machine.

  Endpoint profiles (the topic table in core/dds/include/coop/dds/topics.hpp names one per
  topic; the same name is used for the writer and the reader):
    stream    periodic data: best effort, keep last 1, volatile
    command   the controller's velocity commands: best effort, keep last 1, EXCLUSIVE ownership
              so hot-standby writers can take over, handed over on the topic table's 50 ms
              deadline; no liveliness lease
    actuator  a robot agent's rotor/wheel (or ideal-kinematics velocity) commands to the
              simulator: as command, but SHARED ownership and no deadline (one writer per robot)
    state     latched settings (mission): reliable, transient local, keep last 1
    event     aperiodic events: reliable, transient local, keep last 32
    status    agent status/liveliness: best effort, keep last 1, MANUAL_BY_TOPIC lease 1.5 s
    presence  periodic data whose writer's liveliness matters to the reader (coop/ugv/oa: the
              controller's active set): like stream (best effort, keep last 1, volatile,
              preallocated) plus MANUAL_BY_TOPIC liveliness, lease 250 ms, on writer and reader.
              Every write asserts it, so a writer that stops writing (process killed or frozen
              by SIGSTOP) is reported not alive ~250 ms later (on_liveliness_changed, with its
              publication handle). One writer may publish several instances (robot ids): the
              liveliness is the writer's, not the instance's.
    lockstep  lockstep protocol: reliable, transient local, keep last 8 per agent, up to 128
              agents (coop/sim/step_done is keyed by agent; Fast DDS's default of 10 instances
              stalled a lockstep team of more than 5 UGVs at start). Transient local: a reader
              that matches a writer late (an agent run after another, under start-up load) still
              gets the StepDone written before the match, instead of waiting for it until the
              lockstep timeout. Host topics: up to 64 hosts.
    host_command  coopctl launch -> coopctl host (coop/host/command, keyed by host): reliable,
              transient local (a daemon that starts late gets the current command), keep last 1,
              MANUAL_BY_TOPIC liveliness 2 s asserted by the launcher: a daemon whose launcher
              is lost stops the team's processes. Dynamic history memory (the command carries
              every process's command line).
    host_status   coopctl host -> coopctl launch (coop/host/status, keyed by host): reliable,
              volatile, keep last 1, MANUAL_BY_TOPIC liveliness 2 s (written every 0.5 s).
  With - -time-mode lockstep, a profile X_lockstep (if present) replaces X: stream_lockstep,
  command_lockstep, actuator_lockstep and presence_lockstep are reliable with deeper histories so that no sample
  of a tick is lost, and transient local: an agent announces itself before its readers are matched,
  so the simulator (or an upstream agent) may write a tick's samples before the match; a reader
  that matches late still gets them instead of waiting out the lockstep timeout. (A process
  restarted into a running team leaves out the samples written before it started: coop's
  Reader, not this file.) presence_lockstep keeps MANUAL_BY_TOPIC liveliness but with a 10 s lease:
  in lockstep the wall clock stalls whenever the simulator waits for a slow or dead agent (up to
  - -lockstep-timeout, 2 s by default), during which no agent writes, so a short lease would drop
  live writers. In lockstep it is sim-time staleness (the controller's - -alive-timeout) that
  detects a dead UGV; the 10 s lease is only a backstop.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <!-- maxMessageSize 16384 on every transport (Fast DDS: 64 KB). Each participant keeps
         buffers of that size per receive thread, per flow controller and per send buffer: 64 KB
         ones cost about 0.5 MB of PSS per process. Every periodic sample fits in 16 KB at up to
         64 UGVs (largest: coop/localizer/estimates, 8.9 KB at most); a larger one (a host
         command, a lockstep clock with many marks) is sent in fragments. -->
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>coop_shm</transport_id>
        <type>SHM</type>
        <maxMessageSize>16384</maxMessageSize>
        <!-- A participant's shared-memory port queues the samples sent to it until its receive
             thread takes them; when the queue is full, best-effort samples are dropped. The
             default 512 overflowed at the recorder of a 30-UGV team (about 9600 samples/s: a
             descheduling of 50 ms fills it; 923 samples lost in 10 s). 1024 lost none in the
             same runs and costs about 0.2-0.6 MB of PSS per process (README "Performance"). -->
        <port_queue_capacity>1024</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>coop_udp_loopback</transport_id>
        <type>UDPv4</type>
        <maxMessageSize>16384</maxMessageSize>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <!-- coop_hosts: the code adds this host's address ($COOP_INTERFACE) to a copy. -->
      <transport_descriptor>
        <transport_id>coop_udp_hosts</transport_id>
        <type>UDPv4</type>
        <maxMessageSize>16384</maxMessageSize>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>

    <!-- coop.unicast=shm (read by coop::dds::Participant, shm_unicast.hpp): unicast locators
         (discovery and data) over shared memory only, UDPv4 on 127.0.0.1 for the discovery
         multicast. Without it Fast DDS 2.9 sends every sample over both transports and a peer
         receives it twice (and runs two more UDP receive threads). -->
    <participant profile_name="coop_local">
      <rtps>
        <userTransports>
          <transport_id>coop_shm</transport_id>
          <transport_id>coop_udp_loopback</transport_id>
        </userTransports>
        <!-- 2 send buffers, more only when more threads send at once (Fast DDS's guess
             preallocates one 64 KB buffer per thread that may send: 640 KB per process). -->
        <allocation>
          <send_buffers>
            <preallocated_number>2</preallocated_number>
            <dynamic>true</dynamic>
          </send_buffers>
        </allocation>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
        <propertiesPolicy>
          <properties>
            <property><name>coop.unicast</name><value>shm</value></property>
          </properties>
        </propertiesPolicy>
      </rtps>
    </participant>

    <participant profile_name="coop_udp_local">
      <rtps>
        <userTransports>
          <transport_id>coop_udp_loopback</transport_id>
        </userTransports>
        <!-- 2 send buffers, more only when more threads send at once (Fast DDS's guess
             preallocates one 64 KB buffer per thread that may send: 640 KB per process). -->
        <allocation>
          <send_buffers>
            <preallocated_number>2</preallocated_number>
            <dynamic>true</dynamic>
          </send_buffers>
        </allocation>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="coop_shm_only">
      <rtps>
        <userTransports>
          <transport_id>coop_shm</transport_id>
        </userTransports>
        <!-- 2 send buffers, more only when more threads send at once (Fast DDS's guess
             preallocates one 64 KB buffer per thread that may send: 640 KB per process). -->
        <allocation>
          <send_buffers>
            <preallocated_number>2</preallocated_number>
            <dynamic>true</dynamic>
          </send_buffers>
        </allocation>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="coop_hosts">
      <rtps>
        <userTransports>
          <transport_id>coop_shm</transport_id>
          <transport_id>coop_udp_hosts</transport_id>
        </userTransports>
        <!-- 2 send buffers, more only when more threads send at once (Fast DDS's guess
             preallocates one 64 KB buffer per thread that may send: 640 KB per process). -->
        <allocation>
          <send_buffers>
            <preallocated_number>2</preallocated_number>
            <dynamic>true</dynamic>
          </send_buffers>
        </allocation>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <!-- Fast DDS's 450 ms: the period of a client's announcements until a server
                 answers, and of a server's discovery routine. 100 ms: 30 UGVs matched in
                 1.8 s instead of 2.1-2.7 s, 4 UGVs in 0.6 s instead of 1.3 s. -->
            <clientAnnouncementPeriod><sec>0</sec><nanosec>100000000</nanosec></clientAnnouncementPeriod>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- The Fast DDS discovery servers coopctl launch starts (fast-discovery-server -x
         coop_discovery_server@<this file>; id, address and port from its command line): a 3 s
         lease, so that the clients notice a server that died within 3 s and announce themselves
         again to the one that replaces it (with Fast DDS's 20 s a server restarted at once
         would never hear of the clients that knew its predecessor). -->
    <participant profile_name="coop_discovery_server">
      <rtps>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SERVER</discoveryProtocol>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <!-- Fast DDS's 450 ms: the period of a client's announcements until a server
                 answers, and of a server's discovery routine. 100 ms: 30 UGVs matched in
                 1.8 s instead of 2.1-2.7 s, 4 UGVs in 0.6 s instead of 1.3 s. -->
            <clientAnnouncementPeriod><sec>0</sec><nanosec>100000000</nanosec></clientAnnouncementPeriod>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- coop_discovery_server_local: the same server for one machine (coopctl scale and
         discovery-probe with a server, the tests): its metatraffic over UDPv4 on 127.0.0.1 only,
         builtin transports off, like every default profile here. coop_discovery_server keeps
         Fast DDS's transports: a server of several hosts listens on its host's address. -->
    <participant profile_name="coop_discovery_server_local">
      <rtps>
        <userTransports>
          <transport_id>coop_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SERVER</discoveryProtocol>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <clientAnnouncementPeriod><sec>0</sec><nanosec>100000000</nanosec></clientAnnouncementPeriod>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- ===================== endpoint profiles ===================== -->
    <data_writer profile_name="stream">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>128</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="stream">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>128</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- command: no liveliness lease. The 50 ms deadline (topic table) is what hands ownership
         to the standby (52-62 ms after a kill, FASTDDS-NOTES) and what puts a robot safe; a
         finite lease added nothing to that and disabled writer-side content filtering, so each
         UGV agent received and dropped the N - 1 commands of the others (team CPU at N = 10:
         about 31 % with the lease, 28 % without). Loss of a UGV is detected on `presence`. -->
    <data_writer profile_name="command">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>128</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <ownership><kind>EXCLUSIVE</kind></ownership>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="command">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>128</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <ownership><kind>EXCLUSIVE</kind></ownership>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- actuator: a robot agent's own actuator commands to the simulator (rotor and wheel speeds,
         the ideal-kinematics velocities): one writer per robot, so no standby to hand over to.
         As command but SHARED ownership and no deadline (the topic table gives none): a
         restarted agent's first command acts at once, and no write restarts a deadline timer.
         Each such restart woke Fast DDS's event thread on both ends: at N = 30, 100 wakes a
         second in every UGV agent and about 1000 in the simulator. The simulator judges a
         robot's commands stale itself (its fail-safe). -->
    <data_writer profile_name="actuator">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>128</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <ownership><kind>SHARED</kind></ownership>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="actuator">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>128</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <ownership><kind>SHARED</kind></ownership>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="state">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="state">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="event">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
        <resourceLimitsQos>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="event">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
        <resourceLimitsQos>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="status">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>256</max_samples>
          <max_instances>256</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>1</sec><nanosec>500000000</nanosec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="status">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>256</max_samples>
          <max_instances>256</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>1</sec><nanosec>500000000</nanosec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- presence: stream + MANUAL_BY_TOPIC liveliness (lease 250 ms), see the header. -->
    <data_writer profile_name="presence">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>128</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>0</sec><nanosec>250000000</nanosec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="presence">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>128</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>0</sec><nanosec>250000000</nanosec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="lockstep">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="lockstep">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Lockstep variants: used instead of X when a process runs with - -time-mode lockstep
         (both ends do), so that no sample of a tick can be dropped or overwritten, nor missed
         by a reader matched after it was written (transient local; see the header). -->
    <data_writer profile_name="stream_lockstep">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="stream_lockstep">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <data_writer profile_name="command_lockstep">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2048</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <ownership><kind>EXCLUSIVE</kind></ownership>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="command_lockstep">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2048</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <ownership><kind>EXCLUSIVE</kind></ownership>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <!-- actuator_lockstep: command_lockstep with SHARED ownership (see actuator). -->
    <data_writer profile_name="actuator_lockstep">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2048</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <ownership><kind>SHARED</kind></ownership>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="actuator_lockstep">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2048</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <ownership><kind>SHARED</kind></ownership>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <!-- presence_lockstep: as stream_lockstep, MANUAL_BY_TOPIC liveliness with a 10 s lease (the
         wall clock may stall while the simulator waits for an agent; see the header). -->
    <data_writer profile_name="presence_lockstep">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>10</sec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="presence_lockstep">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>128</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>10</sec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- coopctl launch <-> coopctl host (see the header). -->
    <data_writer profile_name="host_command">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="host_command">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_reader>
    <data_writer profile_name="host_status">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="host_status">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
