<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS (rmw_fastrtps_cpp, the RMW of the ROS 2 Jazzy wheels) discovery by unicast only, for
  networks that do not carry multicast (Wi-Fi, VPNs, cloud subnets, hosts in different subnets).
  Use it on every host of the graph:
    export FASTRTPS_DEFAULT_PROFILES_FILE=/path/to/fastdds_peers.xml
    export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT   # let this file decide discovery
  List the address of every host that runs nodes of the graph (its own may stay in the list).
  The same file with other addresses is used by tests/ros/test_multihost.py.
  It also shortens the heartbeat period of reliable writers from 3 s to 50 ms, as the profile
  that `vbi launch` uses when none is set (ros2_pkgs/vbi_ros/vbi_ros/dds/fastdds_local.xml, which
  explains the choice): with this file set, that one is not used.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="vbi_unicast_discovery" is_default_profile="true">
      <rtps>
        <builtin>
          <!-- An explicit unicast metatraffic locator turns off multicast discovery. -->
          <metatrafficUnicastLocatorList>
            <locator/>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <!-- the field computer (wind node) -->
            <locator><udpv4><address>192.168.10.11</address></udpv4></locator>
            <!-- the workstation (simulator) -->
            <locator><udpv4><address>192.168.10.12</address></udpv4></locator>
            <!-- the car (estimator, recorder) -->
            <locator><udpv4><address>192.168.10.13</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
    <!-- A reader acknowledges (and asks again for what it missed) only in answer to a
         heartbeat: 50 ms instead of 3 s bounds the end-of-run wait for acknowledgements. -->
    <data_writer profile_name="vbi_short_heartbeat" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>50000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
