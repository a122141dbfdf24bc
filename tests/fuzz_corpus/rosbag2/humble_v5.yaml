rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  duration:
    nanoseconds: 2000000000
  files:
  - duration:
      nanoseconds: 2000000000
    message_count: 615
    path: humble_v5_sqlite3.db3
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 615
  relative_file_paths:
  - humble_v5_sqlite3.db3
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: sqlite3
  topics_with_message_count:
  - message_count: 41
    topic_metadata:
      name: /tf
      offered_qos_profiles: ''
      serialization_format: cdr
      type: tf2_msgs/msg/TFMessage
  - message_count: 41
    topic_metadata:
      name: /joint_states
      offered_qos_profiles: ''
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
  - message_count: 41
    topic_metadata:
      name: /tactile/skin_thumb_proximal
      offered_qos_profiles: ''
      serialization_format: cdr
      type: std_msgs/msg/Bool
  - message_count: 41
    topic_metadata:
      name: /tactile/skin_thumb_middle
      offered_qos_profiles: ''
      serialization_format: cdr
      type: std_msgs/msg/Bool
  - message_count: 41
    topic_metadata:
      name: /tactile/skin_thumb_distal
      offered_qos_profiles: ''
      serialization_format: cdr
      type: std_msgs/msg/Bool
  - message_count: 41
    topic_metadata:
      name: /tactile/skin_index_proximal
      offered_qos_profiles: ''
      serialization_format: cdr
      type: std_msgs/msg/Bool
  - message_count: 41
    topic_metadata:
      name: /tactile/skin_index_middle
      offered_qos_profiles: ''
      serialization_format: cdr
      type: std_msgs/msg/Bool
  - message_count: 41
    topic_metadata:
      name: /tactile/skin_index_distal
      offered_qos_profiles: ''
      serialization_format: cdr
      type: std_msgs/msg/Bool
  - message_count: 41
    topic_metadata:
      name: /tactile/skin_middle_proximal
      offered_qos_profiles: ''
      serialization_format: cdr
      type: std_msgs/msg/Bool
  - message_count: 41
    topic_metadata:
      name: /tactile/skin_middle_middle
      offered_qos_profiles: ''
      serialization_format: cdr
      type: std_msgs/msg/Bool
  - message_count: 41
    topic_metadata:
      name: /tactile/skin_middle_distal
      offered_qos_profiles: ''
      serialization_format: cdr
      type: std_msgs/msg/Bool
  - message_count: 41
    topic_metadata:
      name: /tactile/skin_ring_proximal
      offered_qos_profiles: ''
      serialization_format: cdr
      type: std_msgs/msg/Bool
  - message_count: 41
    topic_metadata:
      name: /tactile/skin_ring_middle
      offered_qos_profiles: ''
      serialization_format: cdr
      type: std_msgs/msg/Bool
  - message_count: 41
    topic_metadata:
      name: /tactile/skin_ring_distal
      offered_qos_profiles: ''
      serialization_format: cdr
      type: std_msgs/msg/Bool
  - message_count: 41
    topic_metadata:
      name: /inhand/truth
      offered_qos_profiles: ''
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
  version: 5
