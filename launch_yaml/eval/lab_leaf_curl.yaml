# Evaluation: leaf ICP on the lab leaf-curl protocol (paper 3.1, Table 1, Fig. 11): 3 leaves x 13 gripper poses.
# The simulator (free-running, in lockstep with the Evaluator) feeds the recognition stages; the Evaluator scores
# the segmenter's raw instances and the post-processed leaves per pose against the truth.
#   corn eval lab_leaf_curl [segmenter:=oracle|yolov8_onnx] [merge_method:=circles|exact_offset] [seed:=2]
arguments:
  seed: {default: "1", description: "field, sensor-noise and error-model seed"}
  depth_rms_k_per_m: {default: "0.01", description: "simulated depth RMS error = k z^2 [1/m] (noise sweeps)"}
  free_running: {default: "true", description: "run sim time as fast as the graph computes"}
  duration_s: {default: "0", description: "sim seconds to run (0 = the whole protocol)"}
  out_dir: {default: "eval/lab_leaf_curl", description: "report folder"}
  segmenter: {default: "oracle", description: "segmentation backend: oracle or yolov8_onnx"}
  merge_method: {default: "exact_offset", description: "leaf expansion: circles (paper) or exact_offset"}
  merge_radius_px: {default: "4", description: "leaf expansion radius [px] (4: docs/algorithms/leaf_postprocess.md, radius sweep)"}
  merge_radius_m: {default: "0", description: "metric leaf expansion radius [m]; 0 = merge_radius_px"}
  merge_gap_depth_step_m: {default: "0.05", description: "leaf merge gap rule: no link across a gap farther behind than this [m]; 0 = off"}
  merge_require_contact_depth: {default: "true", description: "leaf merge: no link without depth at the contact; false = linked without evidence"}
  subject_only: {default: "true", description: "ICP of the gripped leaf only (the paper's protocol); false = every leaf in view"}
  segmentation_params: {default: "config/segmentation/oracle.yaml", description: "the segmenter's parameter file"}

include:
  - file: ../include/simulator.yaml
    args: {scenario: lab_leaf_curl, seed: $(arg seed), free_running: $(arg free_running),
           duration_s: $(arg duration_s), lockstep_topic: /eval/frame_done, depth_rms_k_per_m: $(arg depth_rms_k_per_m)}
  - file: ../include/recognition.yaml
    args: {seed: $(arg seed), segmenter: $(arg segmenter), merge_method: $(arg merge_method),
           merge_radius_px: $(arg merge_radius_px), merge_radius_m: $(arg merge_radius_m),
           merge_gap_depth_step_m: $(arg merge_gap_depth_step_m), merge_require_contact_depth: $(arg merge_require_contact_depth),
           segmentation_params: $(arg segmentation_params)}

processes:
  - name: evaluation
    use_sim_time: true
    components:
      - class: cornfusion::evaluation::Evaluator
        name: evaluator
        parameters:
          scenario: lab_leaf_curl
          out_dir: $(arg out_dir)
          instance_topics: [/segmentation/instances, /leaves/checked]
          instance_labels: [raw, post]
          group_by: step
          icp_subject_only: $(arg subject_only)
