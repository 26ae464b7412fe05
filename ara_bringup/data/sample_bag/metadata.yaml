rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 6800000000
  files:
  - duration:
      nanoseconds: 6800000000
    message_count: 35
    path: sample_bag.mcap
    starting_time:
      nanoseconds_since_epoch: 1700000000000000000
  message_count: 35
  relative_file_paths:
  - sample_bag.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 35
    topic_metadata:
      name: /camera/depth_registered/points
      offered_qos_profiles: ''
      serialization_format: cdr
      type: sensor_msgs/msg/PointCloud2
      type_description_hash: 
        RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5
  version: 8
