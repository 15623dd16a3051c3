"""The gain network: its model, training data by gain search, rollout training, ONNX files.

See docs/controller.md for the design and measured figures.
"""
