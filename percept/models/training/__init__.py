"""Training of the percept models (Lightning): ``train.py`` is a thin Hydra entry point over this.

* :mod:`~percept.models.training.config` -- the composed config -> :class:`TrainConfig` dataclasses
  (strict: unknown keys are errors naming them).
* :mod:`~percept.models.training.data` -- splits by source image, augmentation, data modules.
* :mod:`~percept.models.training.modules` -- one LightningModule per model kind.
* :mod:`~percept.models.training.metrics` -- validation / evaluation metrics of each kind.
* :mod:`~percept.models.training.run` -- :func:`train`: fit, resume, test, write the checkpoint.

Lightning is imported only by the modules that need it, so ``import percept.models`` stays light.
"""
from percept.models.training.config import TrainConfig, train_config_from_dict

__all__ = ["TrainConfig", "train_config_from_dict"]
