<?xml version="1.0" encoding="UTF-8" ?>
<!-- TEST ONLY: the negative control of network_no_leak_test.sh. Fast DDS's builtin transports
     (UDPv4 on every interface + multicast discovery). Used only inside that test's private
     network namespace, where the only non-loopback interface is a veth pair that ends in the
     same namespace. Never use it anywhere else. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="leaky_builtin">
      <rtps>
        <useBuiltinTransports>true</useBuiltinTransports>
      </rtps>
    </participant>
    <data_writer profile_name="status">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>1</sec><nanosec>500000000</nanosec></lease_duration>
        </liveliness>
      </qos>
    </data_writer>
    <data_reader profile_name="status">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>1</sec><nanosec>500000000</nanosec></lease_duration>
        </liveliness>
      </qos>
    </data_reader>
  </profiles>
</dds>
