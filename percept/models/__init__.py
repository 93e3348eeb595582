"""percept.models: the three perception networks, their losses, and checkpoint files.

Models (one file each, plain ``nn.Module`` with a dataclass ``Config``):

* ``unet`` (:mod:`percept.models.unet`): ring-area segmenter, (N, C, H, W) -> (N, 1, H, W) logits.
* ``obb_keypoint`` (:mod:`percept.models.obb_keypoint`): anchor-free oriented box + keypoint
  detector; ``encode_targets`` (labels -> targets), ``loss`` (focal + L1 + Wing + CE),
  ``decode`` (outputs -> :class:`~percept.models.obb_keypoint.Detection` lists).
* ``siamese`` (:mod:`percept.models.siamese`): pose-offset network on (bottleneck, live)
  image pairs -> (t, unit q) in the bottleneck end-effector frame; ``label_to_net`` /
  ``net_to_label`` convert to and from the ``pose_pairs`` label frame.

Registry. ``make_model(name, **cfg)`` builds a registered model; an unknown name lists the
valid ones, an unknown config key is a :class:`percept.strict.ConfigError` naming it.
``MODELS`` (a :class:`percept.util.registry.Registry`) maps names to classes; a new model
class sets ``kind`` and ``Config`` and is decorated with ``@register_model``.

Every model can take a pretrained torchvision encoder where a user has its weights file
(``backbone="resnet18", backbone_weights="/path/state_dict.pt"``; the U-Net takes ResNets
only, as its four down stages); the default is none and nothing is ever downloaded.

Checkpoint file format (:mod:`percept.models.checkpoint`): one ``torch.save`` file of plain
values and tensors, read with ``torch.load(weights_only=True)``:
``format`` ("percept-model"), ``schema_version`` (1), ``kind``, ``config`` (constructor
arguments), ``meta`` (camera_preset, input_size [H, W], in_channels, dataset_checksum,
training_command, test_metrics, extra), ``state_dict`` and ``state_sha256`` (digest of the
weights, so flipped bytes are caught). ``save_checkpoint(path, model, meta)`` writes it
atomically; ``load_model(path, expect_kind=None, camera_preset=None)`` returns the eval-mode
module with ``.meta``; any unusable file raises ``CheckpointError`` naming the file and the
reason. ``check_input(image, meta, camera_preset)`` refuses images of another preset or size.
"""
from percept.models.base import MODELS, make_model, model_names, register_model
from percept.models.checkpoint import (CheckpointError, CheckpointMeta, check_input, load_model,
                                       read_checkpoint, save_checkpoint)

__all__ = ["MODELS", "CheckpointError", "CheckpointMeta", "check_input", "load_model", "make_model",
           "model_names", "read_checkpoint", "register_model", "save_checkpoint"]
