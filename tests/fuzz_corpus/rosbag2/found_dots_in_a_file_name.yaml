rosbag2_bagfile_information:
  compression_format: ''
  compressionnoseconds: 2000000000
  files:
  - ;duration:
      ssage_count: 300
    path: jazzy_v9_mcap_split_0.mcap
    starting_time:
        nanoseconds: 1000000000
    message_count: 300
  message_count: 307
  relative_file_paths:
  - j...y_v9_mlap_split_0.mcap
  on_hash: 
        RIHS00_fersion: 9
