<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile (rmw_fastrtps_cpp, Fast DDS 2.14 of the ROS 2 Jazzy wheels) that `vbi launch`
  gives its node processes through FASTRTPS_DEFAULT_PROFILES_FILE, unless the user has set
  FASTRTPS_DEFAULT_PROFILES_FILE or FASTDDS_DEFAULT_PROFILES_FILE (their profile then wins, e.g.
  docker/fastdds_peers.xml, which has the same writer setting).

  It changes one thing: the heartbeat period of reliable writers, 3 s by default, to 50 ms.
  A reader acknowledges samples (and asks for the ones it missed) only in answer to a
  heartbeat, so the simulator's final wait until every subscriber has acknowledged every
  sample, and the resending of a sample a busy subscriber dropped, each take up to one period.
  A writer sends periodic heartbeats only while some matched reader has not acknowledged all
  its samples: an idle or caught-up graph pays nothing, and during an as-fast-as-possible run
  it costs about 20 heartbeats and 20 acknowledgements a second per writer and reader, next to
  thousands of samples. 50 ms keeps the end-of-run wait near 0.05 s (about 1 % of a 20 s run at
  factor 5), and a missed sample is asked for again long before the shallowest deep history
  overwrites it (/wind/field keeps 512 samples, 25 s of simulated time: 5 s of wall time at
  factor 5; /clock and the IMU keep 10000).

  Everything else stays Fast DDS's and rmw_fastrtps_cpp's default: no participant profile
  (discovery is ROS_AUTOMATIC_DISCOVERY_RANGE's), and the ROS QoS of each publisher (reliability,
  durability, history, depth) still comes from the code, since RMW_FASTRTPS_USE_QOS_FROM_XML is
  left unset (rmw_fastrtps_cpp applies the ROS QoS over the XML profile).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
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
