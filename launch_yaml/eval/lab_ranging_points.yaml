# Evaluation: ranging at the four lab measurement points (paper 3.2, Fig. 15, Tables 2-3): the robot stops 1.4,
# 1.0, 0.6 and 0.2 m behind a corn plant 30 cm beside its line. Leaves and stalks are ranged three ways — fused,
# LiDAR-only, depth-only (three ObjectRanging stages on the same screened points; the fused one with MotionFusion's
# confidence weights: registration per sensor against the previous frame, compared with the gyro) — and the Evaluator compares
# each with the truth objects (mean distance and the four hull feature points), per measurement point and split
# at 30 cm. Recognition ICP is scored too.
#   corn eval lab_ranging_points [fusion_mode:=inverse_error] [registration:=pcl_ndt] [seed:=2]
arguments:
  seed: {default: "1", description: "field, sensor-noise and error-model seed"}
  free_running: {default: "true", description: "run sim time as fast as the graph computes"}
  duration_s: {default: "0", description: "sim seconds to run (0 = the whole protocol)"}
  out_dir: {default: "eval/lab_ranging_points", description: "report folder"}
  segmenter: {default: "oracle", description: "segmentation backend: oracle or yolov8_onnx"}
  segmentation_params: {default: "config/segmentation/oracle.yaml", description: "the segmenter's parameter file"}
  lidar_weight: {default: "0.5", description: "fixed LiDAR weight where no confidence weight exists"}
  fusion_mode: {default: "object_noise_model", description: "confidence weights: inverse_error (the component default), paper_literal, noise_model, object_noise_model (the evaluation's choice, docs/results.md)"}
  gyro_bias_mode: {default: "estimate_stationary", description: "MotionFusion's gyro bias: estimate_stationary or fixed (0)"}
  error_window_frames: {default: "1", description: "confidence weights from the mean rotation error of the last n frames"}
  registration: {default: "ndt_lm", description: "registration per sensor: ndt_lm or pcl_ndt"}
  main_cluster: {default: "largest", description: "screening: an object's main cluster, largest or nearest"}
  depth_rms_k_per_m: {default: "0.01", description: "simulated depth RMS error = k z^2 [1/m] (noise sweeps)"}
  lidar_far_accuracy_m: {default: "0.02", description: "simulated LiDAR accuracy (2 sigma) from 0.5 m [m]"}
  gyro_noise_density: {default: "0.00024", description: "simulated gyro noise density [rad/s/sqrt(Hz)]"}

include:
  - file: ../include/simulator.yaml
    args: {scenario: lab_ranging_points, seed: $(arg seed), free_running: $(arg free_running),
           duration_s: $(arg duration_s), lockstep_topic: /eval/frame_done, depth_rms_k_per_m: $(arg depth_rms_k_per_m),
           lidar_far_accuracy_m: $(arg lidar_far_accuracy_m), gyro_noise_density: $(arg gyro_noise_density)}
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
        parameters: {main_cluster: $(arg main_cluster)}
      - class: cornfusion::stalks::StalkClustering
        name: stalks
      - class: cornfusion::fusion::MotionFusion
        name: motion
        parameters: {fusion_mode: $(arg fusion_mode), method: $(arg registration),
                     error_window_frames: $(arg error_window_frames), gyro_bias_mode: $(arg gyro_bias_mode)}
      - class: cornfusion::ranging::ObjectRanging
        name: ranging_fused
        parameters: {input_topic: /stalks/objects, output_topic: /corn/features, mode: fused,
                     weights_topic: /fusion/motion, lidar_weight: $(arg lidar_weight), viewing_origin: base_link}
      - class: cornfusion::ranging::ObjectRanging
        name: ranging_lidar
        parameters: {input_topic: /stalks/objects, output_topic: /corn/features_lidar, mode: lidar,
                     viewing_origin: base_link}
      - class: cornfusion::ranging::ObjectRanging
        name: ranging_depth
        parameters: {input_topic: /stalks/objects, output_topic: /corn/features_depth, mode: depth,
                     viewing_origin: base_link}
  - name: evaluation
    use_sim_time: true
    components:
      - class: cornfusion::evaluation::Evaluator
        name: evaluator
        parameters:
          scenario: lab_ranging_points
          out_dir: $(arg out_dir)
          instance_topics: [/segmentation/instances, /leaves/checked]
          instance_labels: [raw, post]
          feature_topics: [/corn/features, /corn/features_lidar, /corn/features_depth]
          feature_labels: [fused, lidar, depth]
          group_by: site
          only_at_sites: true
