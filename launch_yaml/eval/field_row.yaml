# Evaluation: leaf ICP and stalk clustering in the field (paper 3.1 and 3.4: 10 sites 40 cm apart, ~8 plants
# ahead in view; paper: all 26 plants' stalks clustered). The simulator (free-running, in lockstep with the
# Evaluator) feeds the recognition and fusion stages; the Evaluator scores, per site and against the truth, the
# segmenter's raw instances and the post-processed leaves (ICP), the stalks of FILL-DBSCAN and of plain 3D DBSCAN
# (the baseline) per plant, and whether each plant's stalk keeps one track id over the sites (StalkTracking).
#   corn eval field_row [segmenter:=oracle|yolov8_onnx] [merge_method:=circles|exact_offset] [seed:=2]
#                       [odometry:=ground_truth|motion_estimate]
arguments:
  seed: {default: "1", description: "field, sensor-noise and error-model seed"}
  depth_rms_k_per_m: {default: "0.01", description: "simulated depth RMS error = k z^2 [1/m] (noise sweeps)"}
  free_running: {default: "true", description: "run sim time as fast as the graph computes"}
  duration_s: {default: "0", description: "sim seconds to run (0 = the whole protocol)"}
  out_dir: {default: "eval/field_row", description: "report folder"}
  segmenter: {default: "oracle", description: "segmentation backend: oracle or yolov8_onnx"}
  merge_method: {default: "exact_offset", description: "leaf expansion: circles (paper) or exact_offset"}
  merge_radius_px: {default: "4", description: "leaf expansion radius [px] (4: docs/algorithms/leaf_postprocess.md, radius sweep)"}
  merge_gap_depth_step_m: {default: "0.05", description: "leaf merge gap rule: no link across a gap farther behind than this [m]; 0 = off"}
  merge_require_contact_depth: {default: "true", description: "leaf merge: no link without depth at the contact; false = linked without evidence"}
  segmentation_params: {default: "config/segmentation/oracle.yaml", description: "the segmenter's parameter file"}
  min_depth_coverage: {default: "0.25", description: "screening: objects with valid depth on less of their interior are unmeasured by depth"}
  depth_cluster_tolerance_per_m2: {default: "0.0125", description: "screening: depth clustering distance max(2 cm, min(c z^2, max)) [1/m]; 0 = fixed 2 cm"}
  depth_cluster_tolerance_max_m: {default: "0.05", description: "screening: the range-dependent depth clustering distance at most [m]"}
  # FILL-DBSCAN radii, tuned for the density here (the paper's 0.01 m / 20 are for a dense depth cloud near the
  # camera). The plants are 0.45-1.65 m ahead of the camera and the screening keeps every 2nd depth pixel
  # (depth_stride_px 2): at 1.65 m a point every ~7 mm across a 2-3 cm stalk (3-4 columns), scattered along the ray
  # by the D435's depth noise (0.005 z^2 = 1.4 cm). Runs of sites 1-2: with 0.01 m / 20 the far stalks are noise
  # (every plant in view: 187 of 305 plant-frames missed); with 0.05 m / 20 none of the protocol's plants is missed,
  # but a short visible piece between two sheaths holds fewer than 20 points at all and is dropped (27 of 238
  # plant-frames "partial"); 0.05 m / 10 keeps them (238/238).
  # 0.05 m stays far below half the plant spacing (0.2 m) and the row spacing (0.6 m): no two plants merged.
  plane_eps_m: {default: "0.05", description: "FILL-DBSCAN ground-plane radius [m]"}
  plane_min_points: {default: "10", description: "FILL-DBSCAN ground-plane core size"}
  segment_eps_m: {default: "0.05", description: "3D DBSCAN radius (FILL-DBSCAN segments and the 3D baseline) [m]"}
  segment_min_points: {default: "10", description: "3D DBSCAN core size"}
  # Stalk tracking gate: 0.12 m, not the library's 0.08. A plant's observed centre moves from frame to frame as the
  # segmenter's pieces of its stalk come and go (1 to 5 instances; a leaning stalk's visible part shifts sideways),
  # and with 0.08 m such a jump started a second track (before the drift correction: 27 id switches, 16 of 26
  # plants with one id). Below half the plant spacing (0.2 m), so two plants cannot share a track. A track left
  # without an observation takes one up to 0.18 m away (a centre that jumped past the gate: 4 switches
  # of 2 plants without it); the tracker corrects MotionFusion's drift against the map of confirmed stalks
  # (tracking.hpp; before: 37 cm and 17 deg of yaw by site 10, 23 switches, 18 of 26 plants with one id).
  track_gate_m: {default: "0.12", description: "stalk tracking association gate [m] (below half the plant spacing)"}
  track_reassociate_gate_m: {default: "0.18", description: "stalk tracking: second gate for stalks left unmatched [m]"}
  odometry: {default: "motion_estimate", description: "stalk tracking odometry: motion_estimate (/fusion/motion, as on the robot) or ground_truth (the simulator's pose: the association alone)"}
  fusion_mode: {default: "object_noise_model", description: "confidence weights: inverse_error (the component default), paper_literal, noise_model, object_noise_model (the evaluation's choice, docs/results.md)"}
  gyro_bias_mode: {default: "estimate_stationary", description: "MotionFusion's gyro bias: estimate_stationary or fixed (0)"}

include:
  - file: ../include/simulator.yaml
    args: {scenario: field_row, seed: $(arg seed), free_running: $(arg free_running),
           duration_s: $(arg duration_s), lockstep_topic: /eval/frame_done, depth_rms_k_per_m: $(arg depth_rms_k_per_m)}
  - file: ../include/recognition.yaml
    args: {seed: $(arg seed), segmenter: $(arg segmenter), merge_method: $(arg merge_method),
           merge_gap_depth_step_m: $(arg merge_gap_depth_step_m), merge_require_contact_depth: $(arg merge_require_contact_depth),
           merge_radius_px: $(arg merge_radius_px), segmentation_params: $(arg segmentation_params)}

processes:
  - name: fusion
    use_sim_time: true
    components:
      - class: cornfusion::sync::FusionSync
        name: sync
        parameters: {timeout_s: 1.0, max_pending_references: 20, camera_tolerance_s: 0.05}
      - class: cornfusion::projection::ContourScreening
        name: screening
        parameters: {min_depth_coverage: $(arg min_depth_coverage),
                     depth_cluster_tolerance_per_m2: $(arg depth_cluster_tolerance_per_m2),
                     depth_cluster_tolerance_max_m: $(arg depth_cluster_tolerance_max_m)}
      - class: cornfusion::stalks::StalkClustering
        name: stalks
        parameters: {method: fill_dbscan, plane_eps_m: $(arg plane_eps_m), plane_min_points: $(arg plane_min_points),
                     segment_eps_m: $(arg segment_eps_m), segment_min_points: $(arg segment_min_points)}
      - class: cornfusion::stalks::StalkClustering
        name: stalks_dbscan_3d
        parameters: {method: dbscan_3d, output_topic: /stalks/objects_dbscan_3d, stalks_topic: /stalks/clusters_dbscan_3d,
                     segment_eps_m: $(arg segment_eps_m), segment_min_points: $(arg segment_min_points)}
      - class: cornfusion::fusion::MotionFusion   # /fusion/motion: confidence weights and the base_link odometry
        name: motion
        parameters: {fusion_mode: $(arg fusion_mode), gyro_bias_mode: $(arg gyro_bias_mode)}
      # Field ranging (paper 3.4): fused with the confidence weights, LiDAR-only, depth-only, side by side.
      - class: cornfusion::ranging::ObjectRanging
        name: ranging_fused
        parameters: {input_topic: /stalks/objects, output_topic: /corn/features, mode: fused,
                     weights_topic: /fusion/motion, tracks_topic: /stalks/tracks, viewing_origin: base_link}
      - class: cornfusion::ranging::ObjectRanging
        name: ranging_lidar
        parameters: {input_topic: /stalks/objects, output_topic: /corn/features_lidar, mode: lidar,
                     viewing_origin: base_link}
      - class: cornfusion::ranging::ObjectRanging
        name: ranging_depth
        parameters: {input_topic: /stalks/objects, output_topic: /corn/features_depth, mode: depth,
                     viewing_origin: base_link}
      - class: cornfusion::stalks::StalkTracking
        name: stalk_tracking
        # odometry motion_estimate (default): MotionFusion's registration + gyro odometry, as on the robot;
        # ground_truth: the simulator's pose, so the id figures measure the association alone.
        parameters: {odometry: $(arg odometry), gate_m: $(arg track_gate_m),
                     reassociate_gate_m: $(arg track_reassociate_gate_m), tentative_max_misses: 3}
  - name: evaluation
    use_sim_time: true
    components:
      - class: cornfusion::evaluation::Evaluator
        name: evaluator
        parameters:
          scenario: field_row
          out_dir: $(arg out_dir)
          instance_topics: [/segmentation/instances, /leaves/checked]
          instance_labels: [raw, post]
          stalk_topics: [/stalks/clusters, /stalks/clusters_dbscan_3d]
          stalk_labels: [fill_dbscan, dbscan_3d]
          stalk_track_topic: /stalks/tracks
          row_topic: /stalks/rows            # row lines scored against the field's true rows (docs/algorithms/evaluation.md)
          feature_topics: [/corn/features, /corn/features_lidar, /corn/features_depth]
          feature_labels: [fused, lidar, depth]
          # The paper's protocol: at site k the plants 2k-1 .. 2k+6, 0.65-1.85 m ahead of base_link (pairs 0.4 m
          # apart); the next pair, at 2.25 m, is in view too but outside it.
          stalk_max_distance_m: 2.05
          group_by: site
          only_at_sites: true
