# Experiment group "merge" on lab_leaf_curl (leaf ICP, Fig. 11): how LeafMerge expands the fragments' contours
#   merge_exact_offset    the exact offset (Minkowski sum with a disc, Clipper round joins; the default, the baseline)
#   merge_circles         the paper's construction: circles at equal spacing along every edge, their envelope
#   merge_metric_radius   the exact offset with a metric radius, 1 cm on the leaf (px = fx d / z per fragment)
#                         instead of 8 px
#   merge_no_gap_rule     the exact offset without the gap rule (a link across a gap that lies behind the fragments)
#   merge_no_contact_depth  the exact offset, linking fragments without depth at their contact (as the paper)
# Every file of the group is this text with a different last line; compare them with
#   corn eval --compare launch_yaml/experiments/<a>.yaml launch_yaml/experiments/<b>.yaml ...
arguments:
  seed: {default: "1", description: "field, sensor-noise and error-model seed"}
  free_running: {default: "true", description: "run sim time as fast as the graph computes"}
  duration_s: {default: "0", description: "sim seconds to run (0 = the whole protocol)"}
  out_dir: {default: "eval/experiment", description: "report folder (corn eval --compare sets DIR/<file name>)"}

include:
  - file: ../eval/lab_leaf_curl.yaml
    args: {seed: $(arg seed), free_running: $(arg free_running), duration_s: $(arg duration_s), out_dir: $(arg out_dir),
           merge_method: circles, merge_radius_m: "0"}
