# Fusion, ranging and stalks (DESIGN §5 steps 2, 7, 12-14) in one process, after the recognition stages:
#   /lidar/points, aligned depth, camera info, /imu/data, /leaves/checked -> FusionSync -> /fusion/sync/*
#   -> ContourScreening -> /fusion/object_points -> StalkClustering -> /stalks/objects (one stalk per plant)
#   -> MotionFusion -> /fusion/motion (registration per sensor, IMU comparison, confidence weights),
#                      /fusion/obstacles (fused obstacle cloud)
#   -> StalkTracking -> /stalks/tracks (stable stalk ids in MotionFusion's odometry), /stalks/rows (row lines)
#   -> ObjectRanging (fused with the weights of /fusion/motion, stalk ids from /stalks/tracks) -> /corn/features;
#   OverlayPublisher -> /overlay/image.
arguments:
  ranging_mode: {default: "fused", description: "fused, lidar or depth"}
  lidar_weight: {default: "0.5", description: "fixed LiDAR weight where a frame has no confidence weights"}
  fusion_mode: {default: "object_noise_model", description: "confidence weights: inverse_error (the component default), paper_literal, noise_model, object_noise_model (the evaluation's choice, docs/results.md)"}
  registration: {default: "ndt_lm", description: "registration per sensor: ndt_lm or pcl_ndt"}

processes:
  - name: fusion
    use_sim_time: true
    components:
      - class: cornfusion::sync::FusionSync
        name: sync
        parameters:               # the recognition stages' latency: wait up to 1 s (sim) for a frame's instances
          timeout_s: 1.0
          max_pending_references: 20
          camera_tolerance_s: 0.05
      - class: cornfusion::projection::ContourScreening
        name: screening
      - class: cornfusion::stalks::StalkClustering
        name: stalks
      - class: cornfusion::fusion::MotionFusion
        name: motion
        parameters: {fusion_mode: $(arg fusion_mode), method: $(arg registration)}
      - class: cornfusion::stalks::StalkTracking
        name: stalk_tracking      # the gates of launch_yaml/eval/field_row.yaml (its comment says why)
        parameters: {gate_m: 0.12, reassociate_gate_m: 0.18, tentative_max_misses: 3}
      - class: cornfusion::ranging::ObjectRanging
        name: ranging
        parameters:
          input_topic: /stalks/objects
          weights_topic: /fusion/motion
          tracks_topic: /stalks/tracks   # each stalk's stable id into CornFeature.track_id
          mode: $(arg ranging_mode)
          lidar_weight: $(arg lidar_weight)
          viewing_origin: base_link   # distances as the simulator's truth measures them
      - class: cornfusion::viz::OverlayPublisher
        name: overlay
        parameters:
          outline_topics: [/leaves/checked]
          features_topic: /corn/features
