# The recognition stages (DESIGN §5 steps 3-6): segmentation -> mask post-processing -> equidistant expansion and
# merge -> overlap check, in one process. Included by the evaluation launch files and the full pipeline.
#   /camera/color/image_raw -> /segmentation/instances -> /leaves/postprocessed -> /leaves/merged -> /leaves/checked
arguments:
  seed: {default: "1", description: "error-model seed of the oracle segmenter"}
  segmenter: {default: "oracle", description: "oracle (simulator truth + YOLO-like errors) or yolov8_onnx"}
  segmentation_params: {default: "config/segmentation/oracle.yaml", description: "the segmenter's parameter file"}
  merge_method: {default: "exact_offset", description: "circles (paper 2.2) or exact_offset (Clipper)"}
  merge_radius_px: {default: "4", description: "expansion radius [px]"}
  merge_radius_m: {default: "0", description: "metric expansion radius [m] (px = fx d / z per fragment); 0 = merge_radius_px"}
  merge_gap_depth_step_m: {default: "0.05", description: "gap rule: no link where the gap to be filled lies farther behind the fragments [m]; 0 = off"}
  merge_require_contact_depth: {default: "true", description: "no link without depth at the fragments' contact; false = linked without evidence"}

processes:
  - name: perception
    use_sim_time: true
    components:
      - class: cornfusion::segmentation::Segmenter
        name: segmentation
        parameter_files: [$(arg segmentation_params)]
        parameters:
          backend: $(arg segmenter)
          seed: $(arg seed)
      - class: cornfusion::leaf_postprocess::MaskPostprocess
        name: mask_postprocess
      - class: cornfusion::leaf_postprocess::LeafMerge
        name: leaf_merge
        parameters:
          method: $(arg merge_method)
          radius_px: $(arg merge_radius_px)
          radius_m: $(arg merge_radius_m)
          max_gap_depth_step_m: $(arg merge_gap_depth_step_m)
          require_contact_depth: $(arg merge_require_contact_depth)
      - class: cornfusion::leaf_postprocess::OverlapCheck
        name: overlap_check
