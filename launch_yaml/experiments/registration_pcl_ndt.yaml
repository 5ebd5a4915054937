# Experiment group "registration" on lab_ranging_points: the registration per sensor inside MotionFusion
#   registration_ndt_lm   our NDT with the corrected Levenberg-Marquardt (the default, the baseline)
#   registration_pcl_ndt  PCL's NormalDistributionsTransform (Newton + More-Thuente)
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
           registration: pcl_ndt}
