# Experiment group "fusion weights" on lab_ranging_points (Tables 2-3): MotionFusion's confidence weights
#   fusion_inverse_error  weights inverse to each sensor's rotation error against the IMU (DESIGN's correction of
#                         eq. 19; the component's default, the baseline)
#   fusion_paper_literal  eq. 19 as printed (the LiDAR weighted more the more it disagrees with the IMU)
#   fusion_noise_model    inverse variances of the sensors' range error models times their IMU agreement (ours)
#   fusion_object_noise_model  the same with each sensor's error of its mean over the object: the depth camera's
#                         correlated-patch model, the LiDAR's disagreement with it over the object's last frames (ours)
# Every file of the group is this text with a different last line; compare them with
#   corn eval --compare launch_yaml/experiments/<a>.yaml launch_yaml/experiments/<b>.yaml ...
arguments:
  seed: {default: "1", description: "field, sensor-noise and error-model seed"}
  free_running: {default: "true", description: "run sim time as fast as the graph computes"}
  duration_s: {default: "0", description: "sim seconds to run (0 = the whole protocol)"}
  out_dir: {default: "eval/experiment", description: "report folder (corn eval --compare sets DIR/<file name>)"}

include:
  - file: ../eval/lab_ranging_points.yaml
    args: {seed: $(arg seed), free_running: $(arg free_running), duration_s: $(arg duration_s), out_dir: $(arg out_dir),
           fusion_mode: noise_model}
