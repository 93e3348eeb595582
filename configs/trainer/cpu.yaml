# Lightning Trainer on CPU (percept/models/training/config.py, TrainerConfig); null = that default.
accelerator: cpu
devices: 1
strategy: auto
num_nodes: null
precision: null
max_epochs: null
max_time: null        # "DD:HH:MM:SS"
limit_train_batches: null
limit_val_batches: null
limit_test_batches: null
log_every_n_steps: null
threads: null         # torch CPU threads (null: torch's default)
progress_bar: null
logger: null          # csv | tensorboard | auto (csv, + tensorboard when installed)
gradient_clip_val: null
deterministic: null
