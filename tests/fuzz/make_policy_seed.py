"""Writes the seed of fuzz_policy_weights: a policy weight file of the reference model with the
smallest sensible sizes (a few KiB), so that the fuzzer mutates a real layout quickly.
Usage: /usr/bin/python3 make_policy_seed.py OUT.h5 (run from anywhere; uses inference/python)."""
import os, sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "inference", "python"))
import torch  # noqa: E402
from omnidp_policy import Policy, save_weights  # noqa: E402

torch.manual_seed(0)
tiny = {"frames": 1, "points": 8, "stage_dims": [4], "feature_dim": 4, "attention_hidden": 4,
        "horizon": 4, "step_embed_dim": 4, "down_dims": [4], "kernel_size": 3, "n_groups": 2,
        "train_timesteps": 10, "inference_steps": 2, "state_dim": 43, "action_dim": 28}
save_weights(Policy(tiny), sys.argv[1])
