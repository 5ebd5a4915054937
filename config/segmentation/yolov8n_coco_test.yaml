# Parameters of cornfusion::segmentation::Segmenter with the COCO test model (../shared/data/yolov8n-seg/), for
# trying the yolov8_onnx backend: it finds no corn, but persons (-> stalk) and buses (-> leaf).
# Paths are relative to the working directory (run from the repository root).
backend: yolov8_onnx
model_path: ../shared/data/yolov8n-seg/yolov8n-seg-coco-320.onnx
class_map_file: config/segmentation/coco_test.yaml
imgsz: 0                   # the model's own (320)
confidence_threshold: 0.25
nms_iou_threshold: 0.45
mask_threshold: 0.5
head: auto
