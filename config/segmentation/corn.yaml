# Class map for a custom-trained corn YOLOv8-seg model with the classes leaf and stalk (the Ultralytics
# dataset YAML's `names`). Model class name -> leaf | stalk; classes not listed are dropped.
classes:
  leaf: leaf
  stalk: stalk
# Only for a model whose ONNX metadata has no `names` (not an Ultralytics export): its classes in index order.
# names: [leaf, stalk]
