# Evaluation: stalk clustering on the turntable (paper 3.3, Fig. 19): one corn model 0.8 m in front of the
# standing camera, turned in 72 steps of 5 deg; leaf sheaths hide parts of its stalk, so the segmenter sees it in
# two or more pieces. Per frame the Evaluator checks whether one output stalk holds all of the plant's stalk
# instances and nothing else (docs/algorithms/evaluation.md), for FILL-DBSCAN (the paper's method) and for plain
# DBSCAN in 3D (the baseline: the pieces stay apart), per step and overall. Paper: 69/72 positions (95.8 %).
#   corn eval turntable [plane_eps_m:=0.02] [segment_eps_m:=0.02] [seed:=2]
arguments:
  seed: {default: "1", description: "field, sensor-noise and error-model seed"}
  depth_rms_k_per_m: {default: "0.01", description: "simulated depth RMS error = k z^2 [1/m] (noise sweeps)"}
  free_running: {default: "true", description: "run sim time as fast as the graph computes"}
  duration_s: {default: "0", description: "sim seconds to run (0 = the whole protocol)"}
  out_dir: {default: "eval/turntable", description: "report folder"}
  segmenter: {default: "oracle", description: "segmentation backend: oracle or yolov8_onnx"}
  segmentation_params: {default: "config/segmentation/oracle.yaml", description: "the segmenter's parameter file"}
  # FILL-DBSCAN radii: the paper's 0.01 m / 20. The plant stands 0.8 m from the camera; with every 2nd depth pixel
  # (the screening's depth_stride_px 2) that is a point every ~3.5 mm on the stalk and 3 mm of depth noise
  # (0.005 z^2), dense enough for 20 points in a 1 cm ball (a run with them: no plant-frame missed or partial).
  plane_eps_m: {default: "0.01", description: "FILL-DBSCAN ground-plane radius [m]"}
  plane_min_points: {default: "20", description: "FILL-DBSCAN ground-plane core size"}
  segment_eps_m: {default: "0.01", description: "3D DBSCAN radius (FILL-DBSCAN segments and the 3D baseline) [m]"}
  segment_min_points: {default: "20", description: "3D DBSCAN core size"}

include:
  - file: ../include/simulator.yaml
    args: {scenario: turntable, seed: $(arg seed), free_running: $(arg free_running),
           duration_s: $(arg duration_s), lockstep_topic: /eval/frame_done, depth_rms_k_per_m: $(arg depth_rms_k_per_m)}
  - file: ../include/recognition.yaml
    args: {seed: $(arg seed), segmenter: $(arg segmenter), segmentation_params: $(arg segmentation_params)}

processes:
  - name: fusion
    use_sim_time: true
    components:
      - class: cornfusion::sync::FusionSync
        name: sync
        parameters: {timeout_s: 1.0, max_pending_references: 20, camera_tolerance_s: 0.05}
      - class: cornfusion::projection::ContourScreening
        name: screening
      - class: cornfusion::stalks::StalkClustering
        name: stalks
        parameters: {method: fill_dbscan, plane_eps_m: $(arg plane_eps_m), plane_min_points: $(arg plane_min_points),
                     segment_eps_m: $(arg segment_eps_m), segment_min_points: $(arg segment_min_points)}
      - class: cornfusion::stalks::StalkClustering
        name: stalks_dbscan_3d
        parameters: {method: dbscan_3d, output_topic: /stalks/objects_dbscan_3d, stalks_topic: /stalks/clusters_dbscan_3d,
                     segment_eps_m: $(arg segment_eps_m), segment_min_points: $(arg segment_min_points)}
      - class: cornfusion::stalks::StalkTracking
        name: stalk_tracking
        parameters: {odometry: none}   # the robot stands; the plant turns about its own stalk
  - name: evaluation
    use_sim_time: true
    components:
      - class: cornfusion::evaluation::Evaluator
        name: evaluator
        parameters:
          scenario: turntable
          out_dir: $(arg out_dir)
          instance_topics: [/segmentation/instances, /leaves/checked]
          instance_labels: [raw, post]
          stalk_topics: [/stalks/clusters, /stalks/clusters_dbscan_3d]
          stalk_labels: [fill_dbscan, dbscan_3d]
          stalk_track_topic: /stalks/tracks
          group_by: step
