"""The learned instance segmenter (Mask R-CNN's role in the paper): a small U-Net predicting every
pixel's object type and an instance-boundary signal, instances by connected components per type,
and a calibrated confidence per instance. See docs/segmenter.md.

    python -m amslam_mapping.segmenter train [--device cpu|cuda] [--threads 1] ...
    python -m amslam_mapping.segmenter eval  [--checkpoint PATH] [--dataset DIR]

torch is imported by the submodules only (the package itself stays light).
"""
