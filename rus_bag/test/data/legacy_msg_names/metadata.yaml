rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 2000
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  message_count: 3
  topics_with_message_count:
  - topic_metadata:
      name: /safety/state
      type: rus_interfaces/msg/SafetyState
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        liveliness: system_default
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_775270ee1ba346ddf90e00dac9f028d1d04aa7217b636596fff7e7fd5b4956ba
    message_count: 1
  - topic_metadata:
      name: /ft/wrench
      type: geometry_msgs/msg/WrenchStamped
      serialization_format: cdr
      offered_qos_profiles: []
      type_description_hash: RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77
    message_count: 1
  - topic_metadata:
      name: /sonologger/imu
      type: sensor_msgs/msg/Imu
      serialization_format: cdr
      offered_qos_profiles: []
      type_description_hash: RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
    message_count: 1
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - legacy_msg_names_0.mcap
  files:
  - path: legacy_msg_names_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1700000000000000000
    duration:
      nanoseconds: 2000
    message_count: 3
  custom_data: {}
  ros_distro: jazzy
