# Class map for the COCO test model (../shared/data/yolov8n-seg/): model class name -> leaf | stalk.
# For tests only: COCO has no corn, so a person stands in for a stalk and a bus for a leaf.
# Classes not listed are dropped. See docs/algorithms/segmentation.md.
classes:
  person: stalk
  bus: leaf
