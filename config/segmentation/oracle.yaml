# Parameters of cornfusion::segmentation::Segmenter with the oracle backend: the simulator's ground truth through
# a YOLO-like error model (docs/algorithms/segmentation.md). These are the defaults, spelled out; they are
# calibrated so that the raw leaf ICP of field_row is the paper's YOLOv8 figure, 80.4 % (segmentation.md,
# "Calibration": the sweep, the values and the commands).
backend: oracle
seed: 1
pair_queue_frames: 8
leaf_fragment_probability: 0.15   # a leaf with edge-on or saturated parts breaks there
edge_on_width_px: 5.0             # leaf parts narrower than this are edge-on [px]
saturation_level: 250             # every channel >= this = saturated (256 = off)
stalk_split_probability: 0.7      # a stalk cut by leaves in front is found as one instance per piece
leaf_occlusion_split_probability: 0.1  # an unfragmented leaf cut by an occluder is found as one instance per piece
boundary_jitter_px: 1.0           # standard deviation of the boundary displacement [px]
jitter_scale_px: 8.0              # its correlation length [px]
min_area_px: 20.0                 # pieces smaller are never found (mask resolution) [px]
small_area_px: 150.0              # instances (all their pieces) smaller are missed with small_miss_probability [px]
small_miss_probability: 0.5
miss_probability: 0.02
class_confusion_probability: 0.02
score_mean: 0.85
score_sigma: 0.08
publish_masks: true
